# plot draws the figures of a run (line and scatter plots, colour bars, tissue and stress maps) with
# Cairo into PNG, SVG or PDF bytes. It depends on core only; Cairo stays private to it.
find_package(PkgConfig REQUIRED)
# GLOBAL: the static library's link line names the target in every directory that links fgs_plot.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)
fgs_module(plot DEPS fgs_core)
target_link_libraries(fgs_plot PRIVATE PkgConfig::CAIRO)
