fgs_add_test(test_core SOURCES test_rng.cpp test_grid.cpp test_format.cpp LIBS fgs_core)
