# generate + close + voxelise each paper design at 0.1 mm (and the STL mesh, timed apart).
add_executable(bench_generate bench_generate.cpp)
target_link_libraries(bench_generate PRIVATE fgs_io fgs_porosity fgs_geometry fgs_options OpenMP::OpenMP_CXX)
target_compile_definitions(bench_generate PRIVATE FGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
