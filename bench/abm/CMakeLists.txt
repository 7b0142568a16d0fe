# Speed and memory of the lattice regeneration model.
# bench_abm: a synthetic lattice of the paper's size (no other module needed).
add_executable(bench_abm bench_abm.cpp)
target_link_libraries(bench_abm PRIVATE fgs_abm fgs_options)
# bench_abm_defect: the project's plated-defect lattice of a design file (cells only, no FE).
if(TARGET fgs_io AND TARGET fgs_evaluate)
  add_executable(bench_abm_defect bench_abm_defect.cpp)
  target_link_libraries(bench_abm_defect PRIVATE fgs_io fgs_evaluate fgs_abm fgs_options)
endif()
