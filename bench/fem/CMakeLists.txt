# Elastic solver benchmarks: multigrid-PCG vs Jacobi-PCG.
#   bench_elastic: the synthetic plated-bone model (bench/fem/synthetic_model.hpp).
#   bench_defect:  the real plated-defect model (a design in designs/defects/ovine_femur_30mm.toml).
add_executable(bench_elastic bench_elastic.cpp)
target_link_libraries(bench_elastic PRIVATE fgs_fem fgs_options)
add_executable(bench_defect bench_defect.cpp)
target_link_libraries(bench_defect PRIVATE fgs_io fgs_evaluate fgs_defect fgs_fem fgs_options)
