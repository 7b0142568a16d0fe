#pragma once
/// A study's candidates: each point x is closed for the target porosity once (memoised; the one
/// closure serves its admissibility, its cache key, the case builder of every seed's evaluation and
/// its outputs), evaluated at a fidelity over the fidelity's seeds, and turned into the objectives
/// (minimised form) and scaled constraints the search sees.
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "objectives/objective.hpp"
#include "porosity/closure.hpp"
#include "search/problem.hpp"
#include "study/study.hpp"

namespace fgs::study {

/// Evaluates one closed design (its converged closure) at one fidelity: the coupled model, or a
/// stand-in in tests.
using DesignEvaluator =
    std::function<evaluate::Evaluation(const porosity::ClosureResult&, const evaluate::Fidelity&)>;

/// The coupled evaluator for one defect: build the case from the closure (the solved design's lattice
/// in the defect; no second closure),
/// run FE + regeneration at the fidelity on one thread (candidates run concurrently), no checkpoints.
/// A design that cannot be built, or a day loop that reports a solver failure, gives an infeasible
/// evaluation with the reason. `spec` must outlive the evaluator.
DesignEvaluator coupled_evaluator(const defect::DefectSpec& spec);

/// A candidate after its porosity closure.
struct Candidate {
  std::string reason;  ///< why the closure failed (no closure)
  /// The converged closure, shared by every copy of the candidate; without its voxel labels (the
  /// case builder voxelises the scaffold into the defect's own grid). Null when it failed.
  std::shared_ptr<const porosity::ClosureResult> closure;
  bool ok() const { return closure != nullptr; }
  /// The closed design, or null.
  const geometry::Design* solved() const { return closure ? &closure->design : nullptr; }
};

/// The closure of a study's candidates: the study's quadrature panels, and the voxel check at the
/// defect's lattice spacing (the study's fidelities all share it), as the case builder needs.
porosity::ClosureOptions candidate_closure_options(const Study& study);

/// Validate and close `design` for its target porosity.
Candidate solve_candidate(const geometry::Design& design, const porosity::ClosureOptions& options);

/// The study's objectives and constraints resolved to registry entries once.
struct ResolvedObjectives {
  std::vector<const objectives::Objective*> objectives;   ///< study order
  std::vector<const objectives::Objective*> constraints;  ///< one per study constraint
  /// Raw (study-unit) value of objective i from its minimised form.
  double raw(std::size_t i, double minimised) const;
  /// "name [unit]" of objective i.
  std::string label(std::size_t i) const;
};
/// Resolve the names of `study` (throws std::invalid_argument for an unregistered name, which the
/// study reader has already ruled out).
ResolvedObjectives resolve_objectives(const Study& study);

/// Closures of a run's candidates, keyed by the exact variable values (thread-safe).
class CandidateMemo {
 public:
  explicit CandidateMemo(const Study& study) : study_(study) {}
  Candidate get(std::span<const double> x);

 private:
  const Study& study_;
  std::mutex mutex_;
  std::map<std::string, Candidate> map_;
};

/// The cache key of a solved design (or, when `solved` is null, of the unsolved point x) in `study`
/// at fidelity `f`: "m<model version>:" and a hash of every input that changes the outcome: the
/// defect's content, the objectives and constraints, the fidelity and seeds, and the solved design
/// (for an unsolved point: the base design, the closure panels and x).
std::string study_cache_key(const Study& study, const geometry::Design* solved,
                            std::span<const double> x, const Fidelity& f);
/// True if `key` was written by a model version other than the study's (such records are never used).
bool is_foreign_cache_key(const Study& study, const std::string& key);

/// The outcome of a candidate that has no closure (`!c.ok()`): not ok, with the candidate's reason.
/// The one owner of that rule, for the evaluation here and on a farm's rank 0.
search::Outcome outcome_without_closure(const Candidate& c);

/// Objectives (minimised form, study order) and scaled constraints of candidate `c`, averaged over
/// the seeds of `f`.
search::Outcome evaluate_candidate(const Study& study, const ResolvedObjectives& resolved,
                                   const Candidate& c, const Fidelity& f,
                                   const DesignEvaluator& evaluator);

/// The search problem of `study` at fidelity `f`: one variable per study variable, the study's
/// objectives and constraints; keys from study_cache_key; admissible: the candidate's porosity
/// closure has a solution (so the Bayesian search proposes no design that cannot be built). Every
/// argument must outlive the problem.
search::Problem make_problem(const Study& study, const ResolvedObjectives& resolved, const Fidelity& f,
                             const DesignEvaluator& evaluator, CandidateMemo& memo);

}  // namespace fgs::study
