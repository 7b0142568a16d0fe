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
#include "defect/defect_spec.hpp"
#include "io/defect_io.hpp"
#include "io/study_io.hpp"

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
int run_study_command(const CommonOptions& common, bool pareto, const std::string& cache,
                      bool no_final) {
  // 1. Inputs.
  io::Study study = io::load_study(common.input);
  if (no_final) study.final_fidelity.reset();
  const defect::DefectSpec spec = io::load_defect(study.defect_path.string());
  auto check_lattice = [&](const io::StudyFidelity& f, const std::string& key) {
    if (std::abs(f.fidelity.lattice_mm - spec.mesh.lattice_mm) > 1e-12)
      throw core::InputError(common.input, key, std::to_string(f.fidelity.lattice_mm),
                             "equal to the defect's mesh.lattice_mm (" +
                                 std::to_string(spec.mesh.lattice_mm) + ")");
  };
  check_lattice(study.fidelity, "fidelity.lattice_mm");
  if (study.final_fidelity) check_lattice(*study.final_fidelity, "fidelity.final.lattice_mm");

  // 2. The evaluator: closure + defect lattice + coupled day loop, one design at one fidelity.
  const io::DesignEvaluator evaluator = io::coupled_evaluator(spec);

  // 3-5. Search, outputs.
  io::StudyRunOptions o;
  o.out_dir = common.run_dir();
  o.cache_path = cache;
  o.pareto = pareto;
  o.threads = common.threads;
  o.subcommand = common.subcommand;
  o.progress = [&common](const std::string& line, bool final) {
    progress(common, common.subcommand + " " + line, final);
  };
  const io::StudyRunResult r = io::run_study(study, evaluator, o);
  progress(common,
           common.subcommand + " done: " + std::to_string(r.front_size) +
               (pareto ? " non-dominated designs" : " best design") + ", " +
               std::to_string(r.evaluations) + " evaluations (" + std::to_string(r.cache_hits) +
               " cached), " + core::to_string(r.status) + " -> " + o.out_dir.string(),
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
