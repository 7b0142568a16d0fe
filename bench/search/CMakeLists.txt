# Search against random and Latin-hypercube sampling at an equal evaluation budget.
add_executable(bench_search bench_search.cpp)
target_link_libraries(bench_search PRIVATE fgs_search fgs_core fgs_options)
# The same comparison on the real coupled evaluator at a study's search fidelity.
add_executable(bench_search_real bench_search_real.cpp)
target_link_libraries(bench_search_real PRIVATE fgs_io)
