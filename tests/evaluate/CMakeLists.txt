file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  fgs_add_test(test_evaluate SOURCES ${sources} LIBS fgs_evaluate fgs_io)
endif()
