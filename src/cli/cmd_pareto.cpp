// fgscaffold pareto <study.toml>: the Pareto front of the study's two objectives (e.g. ingrowth
// against peak von Mises stress at 45 % porosity) by an epsilon-constraint (or Tchebycheff) sweep.
//
//   fgscaffold pareto designs/studies/femur_axial_radial.toml      the default study
//   fgscaffold pareto designs/studies/femur_axial.toml --threads 2 --out results/axial-front
//
// Steps: 1 read the study and its defect, 2 an initial Latin-hypercube design ([pareto]
// initial_samples, default 2 * variables + 1), then anchors (each objective alone, started from the
// best sample) fix the normalisation,
// 3 the sweep's sub-problems run in independent chains on the cores (same front whatever the thread
// count), every evaluation cached in <out>.cache and kept in the non-dominated archive, 4 the front
// re-evaluated at the final fidelity, 5 pareto.csv, history.csv, front.svg / front.png with the
// study's reference designs, designs/front_NN.toml, summary.json (hypervolume, reference point).
// Under MPI (`mpirun -np N fgscaffold pareto study.toml`, or --mpi) the evaluations run on ranks
// 1..N-1 and rank 0 keeps the search and the cache (docs/cluster.md).
#include <memory>

#include "cli/command.hpp"
#include "cli/study_command.hpp"

namespace fgs::cli {

namespace {
const bool registered = register_command({
    "pareto",
    "Pareto front of a study's two objectives (epsilon-constraint sweep, archive, hypervolume)",
    [](CLI::App& app) -> Runner {
      auto opt = std::make_shared<StudyCommandOptions>();
      add_study_options(app, *opt, "skip the re-evaluation of the front at the final fidelity");
      return [opt](const CommonOptions& common) { return run_study_command(common, true, *opt); };
    },
});
}  // namespace

}  // namespace fgs::cli
