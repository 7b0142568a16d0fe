# NLopt drivers, scalarisations, Pareto archive, hypervolume, evaluation cache (NLopt only here).
find_package(NLopt REQUIRED)
fgs_module(search DEPS fgs_core NLopt::nlopt OpenMP::OpenMP_CXX)
