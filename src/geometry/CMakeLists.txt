# Pore-size profiles, lattices as implicit fields, voxelisation, surface meshing.
fgs_module(geometry DEPS fgs_core OpenMP::OpenMP_CXX)
