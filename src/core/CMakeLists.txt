fgs_module(core DEPS OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
