# Search against random and Latin-hypercube sampling at an equal evaluation budget.
add_executable(bench_search bench_search.cpp)
target_link_libraries(bench_search PRIVATE fgs_search fgs_core fgs_options)
