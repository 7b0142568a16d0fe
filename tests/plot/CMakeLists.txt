# The plot module, and report.html of every subcommand opened in headless Chromium (skipped when no
# chromium is installed).
fgs_add_test(test_plot SOURCES test_plot.cpp LIBS fgs_plot)
fgs_add_test(test_report SOURCES test_report.cpp LIBS fgs_io fgs_study)
target_compile_definitions(test_report PRIVATE FGS_EXE="$<TARGET_FILE:fgscaffold>")
add_dependencies(test_report fgscaffold)
# cli::Progress lives in the executable's sources; its test compiles it alone (header-only CLI11).
find_package(CLI11 REQUIRED)
fgs_add_test(test_progress SOURCES test_progress.cpp ${PROJECT_SOURCE_DIR}/src/cli/progress.cpp
             LIBS fgs_core CLI11::CLI11 Threads::Threads)
