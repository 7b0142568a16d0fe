find_package(CLI11 REQUIRED)
# One file per subcommand (cmd_*.cpp); each registers itself with the command table.
file(GLOB FGS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(fgscaffold ${FGS_CLI_SOURCES})
target_link_libraries(fgscaffold PRIVATE fgs_io CLI11::CLI11 OpenMP::OpenMP_CXX)
