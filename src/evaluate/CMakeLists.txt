# The coupled FE + ABM day loop, rule of mixtures, metrics, fidelity.
fgs_module(evaluate DEPS fgs_core fgs_geometry fgs_porosity fgs_fem fgs_defect fgs_abm)
