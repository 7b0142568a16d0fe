fgs_module(core DEPS ${CMAKE_DL_LIBS})
