#pragma once
/// Study files (TOML, schema_version = 1, strict) and running a study: the glue between a design
/// family, the evaluator, the named objectives and the search.
///
///   schema_version = 1
///   name = "femur_axial"           description = "..." (optional)
///   defect = "../defects/femur.toml"          (path relative to the study file)
///   [design]      base = "../axial_uniform.toml" (design file; its closure variable is solved for
///                 every candidate), family = uniform | axial | radial | axial_radial (optional
///                 override), axial_shape / radial_shape (optional overrides), target_porosity,
///                 closure_panels (quadrature panels of the closure, 64)
///   [[variables]] key = design key (see design_keys()), lower, upper
///   [[objectives]] name = registered objective (objectives/); search uses the first, pareto two
///   [[constraints]] name = registered objective, max and/or min
///   [fidelity]    horizon_days, fe_element_mm, lattice_mm, fe_update_every_days,
///                 first_fe_update_day, seeds = [..] (objectives are means over seeds)
///   [fidelity.final]  the same keys: the front is re-evaluated there (multi-fidelity; optional)
///   [search]      algorithm, local, max_evaluations, xtol_rel, initial_step, restarts, seed
///   [pareto]      method = epsilon | tchebycheff | weighted_sum, subproblems, chains, augmentation,
///                 anchor_evaluations, subproblem_evaluations, algorithm, reference = [1.1, 1.1],
///                 initial_samples (Latin-hypercube start, seeded by [search] seed; default
///                 2 * variables + 1, 0: none)
///   [[reference]] label, design (design file): marked on the front plot, evaluated like candidates
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "defect/defect_spec.hpp"
#include "evaluate/evaluator.hpp"
#include "geometry/design.hpp"
#include "search/pareto.hpp"

namespace fgs::io {

struct StudyVariable {
  std::string key;  ///< design key, e.g. "profile.axial.pore_start_mm" or "profile.axial.pore_mm[1]"
  double lower = 0, upper = 1;  ///< bounds in the key's unit
};

struct StudyConstraint {
  std::string name;                 ///< registered objective
  std::optional<double> max, min;   ///< value <= max, value >= min (the objective's unit)
};

struct StudyFidelity {
  evaluate::Fidelity fidelity;        ///< fidelity.seed is ignored: seeds below
  std::vector<std::uint64_t> seeds{1};
};

struct StudyReference {
  std::string label;
  std::filesystem::path path;
  geometry::Design design;
};

struct Study {
  std::string name, description;
  std::filesystem::path file;         ///< the study file
  std::filesystem::path defect_path;  ///< resolved against the study file's folder
  std::filesystem::path base_path;
  geometry::Design base;              ///< base design with the study's overrides applied
  int closure_panels = 64;            ///< quadrature panels of the porosity closure per candidate
  std::vector<StudyVariable> variables;
  std::vector<std::string> objectives;
  std::vector<StudyConstraint> constraints;
  StudyFidelity fidelity;
  std::optional<StudyFidelity> final_fidelity;
  search::SearchOptions search;
  search::ParetoOptions pareto;
  std::vector<StudyReference> references;
};

/// Read and check a study file (unknown keys, unknown objective names, bad bounds, a search variable
/// that is also the closure variable ... throw one core::InputError).
Study load_study(const std::string& path);
/// The same from text; relative paths resolve against `base_dir`.
Study parse_study(const std::string& text, const std::string& name,
                  const std::filesystem::path& base_dir);

/// Design keys a study variable may name.
std::vector<std::string> design_keys();
/// The base design with x (one value per study variable) applied.
geometry::Design apply_variables(const Study& study, std::span<const double> x);
/// The study variables' values in `design` (e.g. the base design as a start point).
std::vector<double> variable_values(const Study& study, const geometry::Design& design);

/// Evaluates one (solved) design at one fidelity: the real evaluator, or a stand-in in tests.
using DesignEvaluator =
    std::function<evaluate::Evaluation(const geometry::Design&, const evaluate::Fidelity&)>;

/// The coupled evaluator of the `fgscaffold search` / `pareto` commands for one defect: build the case
/// (lattice of the solved design in the defect), run FE + regeneration at the fidelity on one thread
/// (candidates run concurrently). A design that cannot be built or a solver that fails gives an
/// infeasible evaluation with the reason, never an exception. `spec` must outlive the evaluator.
DesignEvaluator coupled_evaluator(const defect::DefectSpec& spec);

/// The search problem of `study` at fidelity `f`: one variable per study variable, the study's
/// objectives (minimised form, study order) and scaled constraints; every candidate closed for the
/// target porosity (memoised), cache key = solved design + fidelity + seeds (a candidate that cannot
/// be closed is a failed evaluation keyed by its variables). `study`, `f` and `evaluator` must outlive
/// the problem.
search::Problem study_problem(const Study& study, const StudyFidelity& f,
                              const DesignEvaluator& evaluator);

/// Where a reference design sits relative to a front (both in normalised minimised objectives).
struct FrontPlacement {
  bool dominated = false;  ///< some front member is at least as good in both and better in one
  /// min over members p of max_i (p_i - r_i): < 0 when dominated (by that margin in the objective
  /// improved least), > 0 when the front must improve its worse objective by that much to reach r.
  double gap = 0;
  double nearest = 0;         ///< Euclidean distance to the nearest member
  std::size_t nearest_member = 0;  ///< index into `front`
};
/// Placement of `r` against `front` (not empty).
FrontPlacement place_against_front(const std::vector<search::Point2>& front, search::Point2 r);

struct StudyRunOptions {
  std::filesystem::path out_dir;     ///< run folder (staged, committed at the end)
  std::filesystem::path cache_path;  ///< evaluation cache; empty: "<out_dir>.cache"
  bool pareto = true;                ///< false: single-objective search on the first objective
  int threads = 0;                   ///< concurrent sub-problems (0: all cores)
  std::string subcommand = "pareto";
  std::function<void(const std::string&, bool final)> progress;  ///< progress lines
};

/// What a run produced (also written to summary.json).
struct StudyRunResult {
  core::SolveStatus status = core::SolveStatus::kInfeasible;
  std::string message;
  long evaluations = 0, cache_hits = 0;
  double hypervolume = 0, hypervolume_final = 0;
  std::size_t front_size = 0;
  double wall_time_s = 0;
};

/// Run the study and write the run folder: history.csv, pareto.csv (pareto) or best.toml (search),
/// front.svg / front.png, designs/front_NN.toml, summary.json, manifest.json.
StudyRunResult run_study(const Study& study, const DesignEvaluator& evaluator,
                         const StudyRunOptions& options);

}  // namespace fgs::io
