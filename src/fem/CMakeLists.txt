# Voxel hex8 elasticity and poroelasticity, multigrid-preconditioned CG, field recovery.
fgs_module(fem DEPS fgs_core Eigen3::Eigen OpenMP::OpenMP_CXX cholmod)
target_include_directories(fgs_fem PUBLIC /usr/include/suitesparse)
