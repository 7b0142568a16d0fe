find_package(CLI11 REQUIRED)
# One file per subcommand (cmd_*.cpp); each registers itself with the command table.
add_executable(fgscaffold main.cpp cmd_evaluate.cpp cmd_generate.cpp cmd_panel.cpp cmd_pareto.cpp cmd_report.cpp
                          cmd_search.cpp cmd_stress.cpp fe_resolution.cpp progress.cpp section_maps.cpp)
target_link_libraries(fgscaffold PRIVATE fgs_io CLI11::CLI11 OpenMP::OpenMP_CXX)
