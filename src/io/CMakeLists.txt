# io talks to the world: strict TOML in; JSON/CSV/VTK/STL out, figures through fgs_plot; run folders
# and their report.html.
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(fgs_io STATIC csv.cpp defect_io.cpp design_io.cpp report.cpp run_folder.cpp stl.cpp
                          strict_toml.cpp study_io.cpp vti.cpp)
add_library(fgs::io ALIAS fgs_io)
target_compile_definitions(fgs_io PUBLIC FGS_VERSION="${PROJECT_VERSION}")
target_link_libraries(fgs_io PUBLIC fgs_core fgs_plot nlohmann_json::nlohmann_json)
if(TARGET tomlplusplus::tomlplusplus)
  target_link_libraries(fgs_io PUBLIC tomlplusplus::tomlplusplus)
endif()
# io reads and writes the option and result structs of the modules below it: designs, defects, the
# regeneration state (checkpoints) and studies (whose headers bring the search and evaluate structs).
target_link_libraries(fgs_io PUBLIC fgs_geometry fgs_defect fgs_evaluate fgs_study)
