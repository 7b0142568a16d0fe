# Search against random and Latin-hypercube sampling at an equal evaluation budget.
add_executable(bench_search bench_search.cpp)
target_link_libraries(bench_search PRIVATE fgs_search fgs_core fgs_options)
# The same comparison on the real coupled evaluator at a study's search fidelity.
add_executable(bench_search_real bench_search_real.cpp)
target_link_libraries(bench_search_real PRIVATE fgs_io)
# Bayesian optimisation against the epsilon-constraint search, sampling and (if pagmo is installed,
# Debian libpagmo-dev) NSGA-II on analytic problems at budgets of 20 to 100 evaluations.
add_executable(bench_bayes bench_bayes.cpp)
target_link_libraries(bench_bayes PRIVATE fgs_search fgs_core fgs_options)
find_package(Pagmo QUIET)
if(Pagmo_FOUND)
  target_link_libraries(bench_bayes PRIVATE Pagmo::pagmo)
  target_compile_definitions(bench_bayes PRIVATE FGS_HAVE_PAGMO)
else()
  message(STATUS "pagmo not found: bench_bayes runs without NSGA-II")
endif()
