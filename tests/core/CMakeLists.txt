fgs_add_test(test_core SOURCES test_rng.cpp test_grid.cpp LIBS fgs_core)
