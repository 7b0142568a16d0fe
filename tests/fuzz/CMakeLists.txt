# Fuzz targets of the input readers: design, defect and study files, evaluation-cache lines and
# checkpoints (one fuzz_<target>.cpp each, seeds in corpus/<target>/, inputs of past crashes in
# regressions/<target>/).
#
#  - Inside the normal build (this folder is picked up by tests/CMakeLists.txt): each target is
#    linked with replay_main.cpp and run on its seeds and regressions as a plain test, so a crash once
#    found stays fixed.
#  - As a project of its own, configured with clang (scripts/fuzz.sh does this):
#      CXX=clang++ cmake -S tests/fuzz -B build-fuzz && cmake --build build-fuzz
#    the targets are libFuzzer binaries with AddressSanitizer and UndefinedBehaviorSanitizer, the
#    reader libraries (core, geometry, defect, search, io, and evaluate for the checkpoint decoder)
#    instrumented for coverage.
set(FGS_FUZZ_TARGETS design defect study cache_line checkpoint)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.20)
  project(fgscaffold_fuzz LANGUAGES CXX)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "libFuzzer targets need clang: configure with CXX=clang++")
  endif()
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Fuzz CACHE STRING "Build type" FORCE)
  endif()
  # Light optimisation everywhere: the solvers are linked in (the study reader lives beside the study
  # runner) but never run, and -O2 with sanitizers on them costs most of the build.
  set(CMAKE_CXX_FLAGS_FUZZ "-O1 -g1")
  set(FGS_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(FGS_BUILD_BENCH OFF CACHE BOOL "" FORCE)
  get_filename_component(FGS_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
  add_subdirectory(${FGS_ROOT} fgscaffold EXCLUDE_FROM_ALL)
  # Coverage and sanitizers on the code the readers run; the physics modules stay plain.
  set(FGS_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  foreach(lib fgs_core fgs_geometry fgs_defect fgs_search fgs_io fgs_evaluate)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${FGS_SANITIZE})
  endforeach()
  foreach(target ${FGS_FUZZ_TARGETS})
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE fgs_io fgs_options)
    target_compile_options(fuzz_${target} PRIVATE ${FGS_SANITIZE})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer ${FGS_SANITIZE})
    target_compile_definitions(fuzz_${target} PRIVATE FGS_SOURCE_DIR="${FGS_ROOT}")
  endforeach()
else()
  foreach(target ${FGS_FUZZ_TARGETS})
    add_executable(fuzz_replay_${target} fuzz_${target}.cpp replay_main.cpp)
    target_link_libraries(fuzz_replay_${target} PRIVATE fgs_io fgs_options)
    target_compile_definitions(fuzz_replay_${target} PRIVATE FGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    endif()
    add_test(NAME FuzzReplay.${target} COMMAND fuzz_replay_${target} ${inputs})
  endforeach()
endif()
