# Elastic solver benchmark: multigrid-PCG vs Jacobi-PCG on the synthetic plated-bone model.
add_executable(bench_elastic bench_elastic.cpp)
target_link_libraries(bench_elastic PRIVATE fgs_fem fgs_options)
