# The coupled FE + ABM day loop, rule of mixtures, metrics.
fgs_module(evaluate DEPS fgs_core)
