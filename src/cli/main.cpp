// fgscaffold: design functionally graded bone scaffolds.
//
//   fgscaffold generate designs/axial_type2.toml     solve porosity, voxelise, STL, pictures
//   fgscaffold stress   designs/radial_type1.toml    peak von Mises in the plated defect
//   fgscaffold evaluate designs/axial_type2.toml --days 60
//   fgscaffold search   designs/studies/femur_axial.toml
//   fgscaffold pareto   designs/studies/femur_axial_radial.toml
//
// Exit status: 0 success, 2 bad input, 1 anything else.
#include <omp.h>

#include <iostream>
#include <map>
#include <memory>

#include "cli/command.hpp"
#include "core/error.hpp"

namespace fgs::cli {

namespace {
std::map<std::string, Command>& table() {
  static std::map<std::string, Command> commands;
  return commands;
}
}  // namespace

bool register_command(Command command) {
  std::string name = command.name;
  table().emplace(name, std::move(command));
  return true;
}

std::filesystem::path CommonOptions::run_dir() const {
  if (!out.empty()) return out;
  return std::filesystem::path("results") /
         (std::filesystem::path(input).stem().string() + "-" + subcommand);
}

}  // namespace fgs::cli

int main(int argc, char** argv) {
  using namespace fgs::cli;
  CLI::App app{"fgscaffold: functionally graded bone scaffold design"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("fgscaffold ") + FGS_VERSION);
  CommonOptions common;
  for (auto& [name, command] : table()) {
    CLI::App* sub = app.add_subcommand(name, command.description);
    sub->add_option("input", common.input, "input TOML file")->required();
    sub->add_option("--out", common.out, "run folder (default results/<input stem>-<subcommand>)");
    sub->add_option("--threads", common.threads, "worker threads (0: all cores)")
        ->check(CLI::Range(0, 1024));
    sub->add_option("--seed", common.seed, "random seed");
    sub->add_flag("--quiet", common.quiet, "no progress output");
    command.add_options(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  for (auto& [name, command] : table()) {
    if (!app.got_subcommand(name)) continue;
    common.subcommand = name;
    if (common.threads > 0) omp_set_num_threads(common.threads);
    try {
      return command.run(common);
    } catch (const fgs::core::InputError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 1;
    }
  }
  return 1;
}
