# End-to-end tests of the fgscaffold executable: tests/cli/*.cpp run it through std::system.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  fgs_add_test(test_cli SOURCES ${sources} LIBS fgs_io)
  target_compile_definitions(test_cli PRIVATE FGS_EXE="$<TARGET_FILE:fgscaffold>")
  add_dependencies(test_cli fgscaffold)
endif()
