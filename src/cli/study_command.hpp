#pragma once
/// What `search` and `pareto` share (cmd_search.cpp): their options and the study run.
#include <CLI/CLI.hpp>

#include <string>

#include "cli/command.hpp"

namespace fgs::cli {

struct StudyCommandOptions {
  std::string cache;      ///< evaluation cache file; empty: <run folder>.cache
  bool no_final = false;  ///< skip the re-evaluation at the final fidelity
  bool mpi = false;       ///< evaluate on MPI ranks (implied under an MPI launcher)
};

/// Add --cache, --no-final (with its help text) and --mpi to `app`, bound to `opt`.
void add_study_options(CLI::App& app, StudyCommandOptions& opt, const std::string& no_final_help);

/// Run the study named by common.input with the coupled evaluator, in this process or, under MPI, on
/// a farm of ranks; `pareto` false: the single-objective search.
int run_study_command(const CommonOptions& common, bool pareto, const StudyCommandOptions& opt);

}  // namespace fgs::cli
