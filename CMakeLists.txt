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

# Source policy: a module (and a test folder) is its folder, every .cpp in it, globbed with
# CONFIGURE_DEPENDS so that an added file is picked up by the next build; io and cli, whose files are
# few and named by role, list theirs. fgs_module(<name> DEPS <targets...> [PRIVATE_DEPS ...]
# [PRIVATE_INCLUDES ...]) makes the library fgs_<name> (header-only while it has no .cpp), with
# src/ as include root and alias fgs::<name>. DEPS are what its headers expose (PUBLIC); PRIVATE_DEPS
# are used by its sources only (Ceres, NLopt, CHOLMOD) and do not reach its consumers' compile lines.
function(fgs_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS;PRIVATE_INCLUDES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(fgs_${name} STATIC ${sources})
    target_include_directories(fgs_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
    target_include_directories(fgs_${name} PRIVATE ${ARG_PRIVATE_INCLUDES})
    target_link_libraries(fgs_${name} PUBLIC fgs_options ${ARG_DEPS})
    target_link_libraries(fgs_${name} PRIVATE ${ARG_PRIVATE_DEPS})
  else()
    add_library(fgs_${name} INTERFACE)
    target_include_directories(fgs_${name} INTERFACE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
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
