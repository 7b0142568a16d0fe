add_library(fgs_core STATIC error.cpp rng.cpp)
add_library(fgs::core ALIAS fgs_core)
target_include_directories(fgs_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fgs_core PUBLIC fgs_options)
