# Voxel hex8 elasticity and poroelasticity, multigrid-preconditioned CG, field recovery.
# Debian 12's SuiteSparse ships no CMake config: cholmod.h lives under include/suitesparse.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
fgs_module(fem DEPS fgs_core Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE_DEPS ${CHOLMOD_LIBRARY}
           PRIVATE_INCLUDES ${CHOLMOD_INCLUDE_DIR})
