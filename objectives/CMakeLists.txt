# Named objectives and constraints over an evaluation, one file each (self-registering).
fgs_module(objectives DEPS fgs_evaluate)
