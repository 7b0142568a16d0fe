cmake_minimum_required(VERSION 3.20)
project(fgscaffold VERSION 0.1.0 LANGUAGES CXX)

# Tests build only when this is the top-level project (as in fmt).
option(FGS_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(FGS_BUILD_BENCH "Build the benchmarks in bench/" ${PROJECT_IS_TOP_LEVEL})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Common settings every project target links to.
add_library(fgs_options INTERFACE)
target_compile_features(fgs_options INTERFACE cxx_std_20)
target_compile_options(fgs_options INTERFACE -Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

# fgs_module(<name> DEPS <targets...>): the library fgs_<name> from every .cpp in the current folder
# (header-only while it has none), with src/ as include root and alias fgs::<name>.
function(fgs_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;INCLUDES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(fgs_${name} STATIC ${sources})
    target_include_directories(fgs_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}
                               ${ARG_INCLUDES})
    target_link_libraries(fgs_${name} PUBLIC fgs_options ${ARG_DEPS})
  else()
    add_library(fgs_${name} INTERFACE)
    target_include_directories(fgs_${name} INTERFACE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}
                               ${ARG_INCLUDES})
    target_link_libraries(fgs_${name} INTERFACE fgs_options ${ARG_DEPS})
  endif()
  add_library(fgs::${name} ALIAS fgs_${name})
endfunction()

# Modules: arrows only point down this list (see README, "Architecture").
foreach(module src/core src/plot src/geometry src/porosity src/fem src/defect src/abm src/evaluate
               src/search objectives src/study src/io src/cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(FGS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FGS_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
