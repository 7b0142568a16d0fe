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
#include <cstdio>
#include <mutex>
#include <optional>

#include "cli/command.hpp"
#include "cli/progress.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "io/report.hpp"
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
  // 1. Inputs: the study and the defect and design files it names.
  study::Study study = io::load_study(common.input);
  if (no_final) study.final_fidelity.reset();
  if (auto rule = study::lattice_rule(study.fidelity, study.defect); !rule.empty())
    throw core::InputError(common.input, "fidelity.lattice_mm",
                           core::format_number(study.fidelity.fidelity.lattice_mm), rule);
  if (study.final_fidelity)
    if (auto rule = study::lattice_rule(*study.final_fidelity, study.defect); !rule.empty())
      throw core::InputError(common.input, "fidelity.final.lattice_mm",
                             core::format_number(study.final_fidelity->fidelity.lattice_mm), rule);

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

  // 3. The search with the coupled evaluator (closure + defect lattice + day loop per candidate),
  // each evaluation counted for the progress bar. Its total is the search budget plus the reference
  // designs (an upper bound: the search may stop early and cache hits take no time); evaluations at
  // the final fidelity are counted on a line of their own, without an ETA.
  const study::DesignEvaluator coupled = study::coupled_evaluator(study.defect);
  const std::string prefix = common.subcommand + " " + study.name;
  const long budget =
      pareto ? search::initial_sample_count(study.pareto, study.variables.size()) +
                   4L * study.pareto.anchor_search.max_evaluations +
                   long(study.pareto.subproblems) * study.pareto.sweep_search.max_evaluations
             : long(study.search.max_evaluations);
  Progress bar(common, prefix,
               double((budget + long(study.references.size())) * long(study.fidelity.seeds.size())),
               "evaluations", true);
  std::mutex final_mutex;
  std::optional<Progress> final_bar;
  const evaluate::Fidelity at_search = study.fidelity.fidelity;
  const study::DesignEvaluator evaluator = [&](const geometry::Design& d, const evaluate::Fidelity& f) {
    evaluate::Evaluation e = coupled(d, f);
    if (f.horizon_days == at_search.horizon_days && f.fe_element_mm == at_search.fe_element_mm) {
      bar.advance(1, !pareto);  // pareto: the run's line after each evaluation shows the count
    } else {
      std::lock_guard<std::mutex> lock(final_mutex);
      if (!final_bar) final_bar.emplace(common, prefix + " at the final fidelity", 0.0, "evaluations");
      final_bar->advance(1, true);
    }
    return e;
  };
  study::RunOptions o;
  o.pareto = pareto;
  o.threads = common.threads;
  o.progress = [&](const std::string& line, bool final) {
    if (final) bar.message(common.subcommand + " " + line);
    else bar.note(line);
  };
  const study::StudyResult r = study::run_study(study, evaluator, cache, o);
  bar.finish();
  if (final_bar) final_bar->finish();

  // 4. The run folder, with its report.
  io::StudyRunFolder folder{out_dir, cache_path, common.subcommand, common.threads};
  folder.before_commit = [](const std::filesystem::path& staged) {
    if (const std::string e = io::write_report_or_error(staged); !e.empty())
      std::fprintf(stderr, "warning: %s\n", e.c_str());
  };
  io::write_study_run(study, r, folder);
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
