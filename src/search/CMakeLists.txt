# NLopt drivers, scalarisations, Pareto archive, hypervolume, evaluation cache, Gaussian-process
# surrogates and Bayesian optimisation (NLopt only here).
find_package(NLopt REQUIRED)
fgs_module(search DEPS fgs_core Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE_DEPS NLopt::nlopt)
