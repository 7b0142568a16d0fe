# Speed and memory of the lattice regeneration model on a realistic defect lattice.
add_executable(bench_abm bench_abm.cpp)
target_link_libraries(bench_abm PRIVATE fgs_abm fgs_options)
