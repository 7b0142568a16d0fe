file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  fgs_add_test(test_fem SOURCES ${sources} LIBS fgs_fem)
endif()
# test_cholmod_analysis drives CHOLMOD directly (CHOLMOD_* are cache entries of src/fem).
if(TARGET test_fem)
  target_include_directories(test_fem PRIVATE ${CHOLMOD_INCLUDE_DIR})
  target_link_libraries(test_fem PRIVATE ${CHOLMOD_LIBRARY})
endif()
