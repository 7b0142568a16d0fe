find_package(GTest REQUIRED)
include(GoogleTest)

# fgs_add_test(<name> SOURCES <files...> LIBS <targets...>): one GoogleTest executable per module.
function(fgs_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main fgs_options)
  target_compile_definitions(${name} PRIVATE FGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             FGS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB FGS_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${FGS_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
