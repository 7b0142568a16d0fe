#pragma once
/// The subcommand table. Each cmd_<name>.cpp defines one Command and registers it at static
/// initialisation, so adding a subcommand is adding a file.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace fgs::cli {

/// Options every subcommand takes (see README, "Command line").
struct CommonOptions {
  std::string input;     ///< the input TOML (design, defect or study)
  std::string out;       ///< run folder; empty: results/<input stem>-<subcommand>
  int threads = 0;       ///< 0: all cores
  std::uint64_t seed = 1;
  bool quiet = false;
  std::string subcommand;

  /// The run folder to write: --out, or results/<input stem>-<subcommand>.
  std::filesystem::path run_dir() const;
};

struct Command {
  std::string name;
  std::string description;
  /// Add the subcommand's own options (values stored by the command file itself).
  std::function<void(CLI::App&)> add_options;
  /// Run; returns the exit status. May throw core::InputError (exit 2) or std::exception (exit 1).
  std::function<int(const CommonOptions&)> run;
};

/// Register a command; returns true so it can initialise a static.
bool register_command(Command command);

/// Print a progress line to stderr unless quiet (overwrites the line when on a terminal); defined in
/// progress.cpp, whose cli::Progress adds a bar and an ETA.
void progress(const CommonOptions& common, const std::string& line, bool final = false);

}  // namespace fgs::cli
