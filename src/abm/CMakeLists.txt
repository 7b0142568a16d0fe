# The lattice agent-based regeneration model: cells, rules, stepping.
fgs_module(abm DEPS fgs_core OpenMP::OpenMP_CXX)
