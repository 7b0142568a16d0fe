# Elastic solver benchmarks: multigrid-PCG vs Jacobi-PCG.
#   bench_elastic: the synthetic plated-bone model (bench/fem/synthetic_model.hpp).
#   bench_defect:  the real plated-defect model (a design in designs/defects/ovine_femur_30mm.toml).
add_executable(bench_elastic bench_elastic.cpp)
target_link_libraries(bench_elastic PRIVATE fgs_fem fgs_options)
add_executable(bench_defect bench_defect.cpp)
target_link_libraries(bench_defect PRIVATE fgs_io fgs_evaluate fgs_defect fgs_fem fgs_options)
#   coarse_space_study: assembled-matrix study of coarse spaces split by stiffness class (diagnostic).
add_executable(coarse_space_study coarse_space_study.cpp)
target_include_directories(coarse_space_study PRIVATE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(coarse_space_study PRIVATE fgs_io fgs_evaluate fgs_defect fgs_fem OpenMP::OpenMP_CXX ${CHOLMOD_LIBRARY})
#   bench_poro_updates: the regeneration loop's poroelastic updates, recorded and replayed with reuse variants.
add_executable(bench_poro_updates bench_poro_updates.cpp)
target_link_libraries(bench_poro_updates PRIVATE fgs_io fgs_evaluate fgs_abm fgs_defect fgs_fem fgs_options OpenMP::OpenMP_CXX)
