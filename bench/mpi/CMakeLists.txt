# The MPI farm: scheduling overhead with a synthetic evaluation (bench_mpi_farm, run under mpirun by
# bench_mpi.sh) and a discrete-event simulation of many workers from a measured history (simulate_farm).
add_executable(bench_mpi_farm bench_mpi_farm.cpp)
target_link_libraries(bench_mpi_farm PRIVATE fgs_study fgs_options Threads::Threads)
add_executable(simulate_farm simulate_farm.cpp)
target_link_libraries(simulate_farm PRIVATE fgs_io fgs_search fgs_options)
