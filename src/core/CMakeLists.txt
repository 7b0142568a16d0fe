fgs_module(core)
