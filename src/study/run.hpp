#pragma once
/// Running a study: the search at the study's fidelity, the reference designs, and the front (or best
/// design) again at the final fidelity. Returns everything the run folder shows as a StudyResult; writes
/// no files (io::write_study_run does).
#include <array>
#include <functional>
#include <optional>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "search/cache.hpp"
#include "search/pareto.hpp"
#include "study/candidates.hpp"
#include "study/study.hpp"

namespace fgs::study {

/// One evaluation of a run, in the study's units.
struct Point {
  std::vector<double> x;             ///< the variables, study order
  int task = 0;                      ///< which stage or sub-problem asked for it
  bool ok = false;                   ///< the evaluation succeeded
  bool feasible = false;             ///< ok and every constraint met
  bool cached = false;               ///< served from the evaluation cache
  double time_s = 0;                 ///< wall time of the evaluation [s]
  std::string reason;                ///< why ok is false
  std::vector<double> objectives;    ///< raw values (objective units), study order; empty unless ok
  std::vector<double> constraints;   ///< scaled constraint values g (feasible when <= 0); empty unless ok
  bool solved = false;               ///< the porosity closure converged
  double closure_value = 0;          ///< the solved closure variable (NaN unless solved)
  double model_porosity = 0;         ///< the closure's model porosity (NaN unless solved)
  geometry::Design design;           ///< the solved design (when solved)
};

/// Where a reference design sits relative to a front (both in normalised minimised objectives).
struct FrontPlacement {
  bool dominated = false;  ///< some front member is at least as good in both and better in one
  /// min over members p of max_i (p_i - r_i): < 0 when dominated (by that margin in the objective
  /// improved least), > 0 when the front must improve its worse objective by that much to reach r.
  double gap = 0;
  double nearest = 0;              ///< Euclidean distance to the nearest member
  std::size_t nearest_member = 0;  ///< index into `front`
};
/// Placement of `r` against `front` (not empty).
FrontPlacement place_against_front(const std::vector<search::Point2>& front, search::Point2 r);

/// A reference design at the search fidelity and, with a final fidelity, there too.
struct ReferenceResult {
  std::string label;
  bool ok = false;
  std::vector<double> objectives;  ///< raw values when ok
  std::string reason;
  bool final_ok = false;
  std::vector<double> final_objectives;
  std::string final_reason;
  /// Against the search-fidelity front (Pareto runs with a front only).
  std::optional<FrontPlacement> placement;
  search::Point2 normalised{0, 0};
};

struct StudyResult {
  core::SolveStatus status = core::SolveStatus::kInfeasible;
  std::string message;
  bool pareto = true;
  std::vector<std::string> objective_labels;  ///< "name [unit]", study order
  std::vector<bool> objective_maximised;      ///< each objective's sense, study order
  std::string closure_key;                    ///< the design key the closure solves
  std::vector<Point> history;                 ///< every evaluation the search asked for, in order
  std::vector<std::size_t> front;             ///< indices into history: the front or the best design
  std::vector<Point> final_points;            ///< the front again at the final fidelity (same order)
  std::vector<std::size_t> final_front;       ///< indices into final_points (Pareto runs)
  std::vector<ReferenceResult> references;
  long evaluations = 0, cache_hits = 0;       ///< fresh evaluations and cache hits of the search
  std::size_t cached_total = 0;               ///< records in the cache at the end
  long final_evaluations = 0;                 ///< fresh evaluations at the final fidelity
  // Pareto runs:
  double hypervolume = 0, hypervolume_sweep = 0, hypervolume_final = 0;
  /// Hypervolume of the feasible evaluations among the first k + 1 of `history` (normalisation and
  /// reference point of the result), k = 0 .. history.size() - 1.
  std::vector<double> hypervolume_trace;
  search::Point2 reference_point{1.1, 1.1};
  search::Normalisation normalisation, final_normalisation;
  bool anchors_widened = false;
  // Single-objective runs:
  bool returned_point_feasible = false;
  double wall_time_s = 0;
};

/// One evaluation a study run asks for, by what identifies it in every process that holds the study:
/// the fidelity (0: the study's, 1: the final one) and either the variables x or a reference design.
struct EvaluationRequest {
  int fidelity = 0;            ///< 0: study.fidelity, 1: *study.final_fidelity
  std::vector<double> x;       ///< the candidate's variables (reference < 0)
  int reference = -1;          ///< index into study.references, or -1 for a candidate
  /// The requester's converged closure of the design (porosity::rebuild_solved), so that the
  /// evaluating process does not close it again: the closure variable's value (NaN: none sent,
  /// close here) and the model offset the voxel check left.
  double closure_value = std::numeric_limits<double>::quiet_NaN();
  double closure_model_offset = 0.0;
};

/// Where a request is evaluated: serve_request in this process, or a farm of other processes that
/// hold the same study (the MPI backend). Must be thread-safe; the run calls it from several threads.
using RemoteEvaluateFn = std::function<search::Outcome(const EvaluationRequest&)>;

/// Evaluate `request` in this process: close the candidate (or reference design) and evaluate it at
/// the requested fidelity (what a worker of a farm does with a request it receives).
search::Outcome serve_request(const Study& study, const ResolvedObjectives& resolved,
                              const DesignEvaluator& evaluator, const EvaluationRequest& request);

struct RunOptions {
  bool pareto = true;  ///< false: single-objective search on the first objective
  int threads = 0;     ///< concurrent evaluations (0: all cores); the result does not depend on it
  /// Set: every evaluation not found in the cache is sent there instead of run in this process
  /// (cache look-ups, keys and closures for keys stay here). The result does not depend on it.
  RemoteEvaluateFn remote;
  /// Progress lines (final = a line to keep rather than overwrite).
  std::function<void(const std::string&, bool final)> progress;
};

/// Run `study` with `evaluator`, every evaluation looked up in and stored to `cache`:
/// 1 resolve the objectives, 2 the search problem at the study's fidelity, 3 the search (Pareto front
/// or single objective), 4 the reference designs, 5 the front again at the final fidelity, 6 the
/// result in study units. Throws core::InputError for a Pareto run without two objectives.
StudyResult run_study(const Study& study, const DesignEvaluator& evaluator,
                      search::EvaluationCache& cache, const RunOptions& options);

}  // namespace fgs::study
