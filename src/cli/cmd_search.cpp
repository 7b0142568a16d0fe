// fgscaffold search <study.toml>: the gradient profile that best meets the study's first objective
// under its constraints (NLopt; the algorithm and budget come from the study's [search] table).
//
//   fgscaffold search designs/studies/femur_axial.toml            most ingrowth, peak <= 100 MPa
//   fgscaffold search designs/studies/femur_axial.toml --no-final --out results/axial-search
//
// Steps: 1 read the study and its defect (strict), 2 each candidate: porosity closure (a design that
// cannot be closed is infeasible and recorded), coupled FE + regeneration at the study's fidelity,
// named objectives and constraints, 3 NLopt search with every evaluation cached in <out>.cache (a
// rerun or an interrupted run re-evaluates nothing), 4 the best design re-evaluated at the final
// fidelity, 5 history.csv, best.csv, designs/best_00.toml, summary.json, manifest.json.
#include <algorithm>
#include <cmath>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "io/study_io.hpp"
#include "search/cache.hpp"
#include "study/candidates.hpp"
#include "study/run.hpp"

namespace fgs::cli {

namespace {
struct StudyCommandOptions {
  std::string cache;
  bool no_final = false;
};
StudyCommandOptions search_opts;

void add_search_options(CLI::App& app) {
  app.add_option("--cache", search_opts.cache, "evaluation cache file (default <out>.cache)");
  app.add_flag("--no-final", search_opts.no_final, "skip the re-evaluation at the final fidelity");
}
}  // namespace

/// Shared by `search` and `pareto`: run the study named by common.input with the coupled evaluator.
int run_study_command(const CommonOptions& common, bool pareto, const std::string& cache_option,
                      bool no_final) {
  // 1. Inputs: the study and the defect and design files it names (checked against each other).
  study::Study study = io::load_study(common.input);
  if (no_final) study.final_fidelity.reset();

  // 2. The evaluation cache: every evaluation of every run of this study, appended as it completes.
  const std::filesystem::path out_dir = common.run_dir();
  const std::filesystem::path cache_path =
      cache_option.empty() ? std::filesystem::path(out_dir.string() + ".cache")
                           : std::filesystem::path(cache_option);
  search::FileCache cache(cache_path);
  const std::size_t foreign = cache.count_keys(
      [&study](const std::string& key) { return study::is_foreign_cache_key(study, key); });
  if (foreign > 0)
    progress(common,
             common.subcommand + " cache " + cache_path.string() + ": " + std::to_string(foreign) +
                 " records of another model version are ignored (this is model version " +
                 study.model_version + ")",
             true);
  if (cache.loaded() > foreign)
    progress(common,
             common.subcommand + " resuming: " + std::to_string(cache.loaded() - foreign) +
                 " cached evaluations in " + cache_path.string(),
             true);

  // 3. The search with the coupled evaluator (closure + defect lattice + day loop per candidate).
  study::RunOptions o;
  o.pareto = pareto;
  o.threads = common.threads;
  o.progress = [&common](const std::string& line, bool final) {
    progress(common, common.subcommand + " " + line, final);
  };
  const study::StudyResult r =
      study::run_study(study, study::coupled_evaluator(study.defect), cache, o);

  // 4. The run folder.
  io::write_study_run(study, r, {out_dir, cache_path, common.subcommand, common.threads});
  progress(common,
           common.subcommand + " done: " + std::to_string(r.front.size()) +
               (pareto ? " non-dominated designs" : " best design") + ", " +
               std::to_string(r.evaluations) + " evaluations (" + std::to_string(r.cache_hits) +
               " cached), " + core::to_string(r.status) + " -> " + out_dir.string(),
           true);
  return r.status == core::SolveStatus::kInfeasible ? 1 : 0;
}

namespace {
const bool registered = register_command({
    "search",
    "single-objective design search of a study (first objective, under its constraints)",
    add_search_options,
    [](const CommonOptions& common) {
      return run_study_command(common, false, search_opts.cache, search_opts.no_final);
    },
});
}  // namespace

}  // namespace fgs::cli
