# The plated-defect model: regions, materials, loads and boundary conditions on voxel grids.
fgs_module(defect DEPS fgs_core fgs_abm fgs_geometry fgs_fem OpenMP::OpenMP_CXX)
