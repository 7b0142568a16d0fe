#pragma once
/// Two-objective Pareto fronts: an initial space-filling design (Latin hypercube) seeds the archive and
/// the start points, anchors (lexicographic single-objective optima) fix the normalisation,
/// then a sweep of scalarised sub-problems (epsilon-constraint, augmented Tchebycheff or weighted sum)
/// runs on the machine's cores in independent chains, each warm-started along its part of the sweep.
/// Every evaluation of the whole run feeds a non-dominated archive; the front's quality is the 2-D
/// hypervolume in normalised objectives against a stated reference point.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "search/optimise.hpp"

namespace fgs::search {

/// A point in objective space (both minimised).
using Point2 = std::array<double, 2>;

/// Indices into `points` of the non-dominated ones, sorted by the first objective (then the second,
/// then index); of identical points only the first is kept. Non-finite points are ignored.
std::vector<std::size_t> non_dominated(const std::vector<Point2>& points);

/// Area dominated by `points` and bounded by `reference` (minimisation); points not strictly better
/// than the reference in both objectives add nothing.
double hypervolume_2d(const std::vector<Point2>& points, Point2 reference);

/// Affine map of each objective onto [0, 1] between the ideal (0) and the nadir (1).
struct Normalisation {
  Point2 ideal{0, 0};
  Point2 nadir{1, 1};
  double normalise(std::size_t i, double f) const;
  double denormalise(std::size_t i, double u) const;
  Point2 normalise(Point2 f) const { return {normalise(0, f[0]), normalise(1, f[1])}; }
};

enum class Scalarisation2 {
  kEpsilonConstraint,  ///< min f1 + rho f2  s.t.  f2 <= eps_k          (normalised objectives)
  kTchebycheff,        ///< min max(w f1, (1 - w) f2) + rho (f1 + f2)
  kWeightedSum,        ///< min w f1 + (1 - w) f2 (misses non-convex parts of a front)
};
std::optional<Scalarisation2> scalarisation_from_name(std::string_view name);  ///< epsilon, tchebycheff, weighted_sum
const char* to_string(Scalarisation2 method);

struct ParetoOptions {
  Scalarisation2 method = Scalarisation2::kEpsilonConstraint;
  int subproblems = 20;       ///< sweep points between the anchors (eps_k or w_k = 1 - (k+1)/(K+1))
  int chains = 4;             ///< independent warm-started chains (a property of the study, not of
                              ///< the thread count, so the front does not depend on it)
  double augmentation = 1e-3; ///< rho: makes every sub-problem's optimum Pareto-optimal, not weakly
  double anchor_tolerance = 1e-6;  ///< lexicographic step: f_i <= f_i* + tol * (spread of f_i seen)
  SearchOptions anchor_search;     ///< each of the two anchor stages
  SearchOptions sweep_search;      ///< each sub-problem
  Point2 reference{1.1, 1.1};      ///< hypervolume reference point, normalised objectives
  int threads = 0;                 ///< 0: OpenMP default
  /// Latin-hypercube points evaluated (in parallel) before the anchors; all of them enter the
  /// archive and count towards the budget. Each anchor starts from the best of them for its
  /// objective, each sweep chain from a different one. -1: 2 * variables + 1; 0: none (anchors
  /// start at the box centre).
  int initial_samples = -1;
  std::uint64_t seed = 1;          ///< seed of the initial design (deterministic for a seed)
  /// The first rule broken, if any (the one owner of these ranges; keys: the member names, the
  /// nested searches' as "anchor_search.max_evaluations").
  core::Violation validate() const;
};

/// The rule of a hypervolume reference point in normalised objectives: each coordinate in (1, 100]
/// (beyond the nadir, so the anchors count; not so far that the front's shape stops mattering).
core::Violation reference_violation(Point2 reference);

/// Number of initial samples `options` asks for on a problem of `variables` variables.
int initial_sample_count(const ParetoOptions& options, std::size_t variables);

/// Latin hypercube of `count` points in the box of `problem`: for every variable, each of the
/// `count` equal strata of its range holds exactly one point (uniform inside its stratum).
/// Deterministic for (seed, count, box). Shape: count x variables.
std::vector<std::vector<double>> latin_hypercube(const Problem& problem, int count,
                                                 std::uint64_t seed);

/// Progress after each evaluation (from worker threads, serialised).
struct ParetoProgress {
  long evaluations = 0;     ///< fresh evaluations so far
  long cache_hits = 0;
  int subproblems_done = 0;
  int subproblems_total = 0;
  Point2 best_f{0, 0};      ///< best feasible value of each objective so far (raw units)
  bool normalised = false;  ///< anchors done: hypervolume is meaningful
  double hypervolume = 0;   ///< normalised hypervolume of the archive so far
  std::size_t front_size = 0;
};
using ParetoProgressFn = std::function<void(const ParetoProgress&)>;

struct SubproblemResult {
  int index = 0;          ///< k, 0-based
  double parameter = 0;   ///< eps_k (normalised f2 bound) or w_k (weight of f1)
  int chain = 0;
  SearchResult search;    ///< best point and the sub-problem's own history
};

struct ParetoResult {
  core::SolveStatus status = core::SolveStatus::kInfeasible;  ///< infeasible: an anchor failed
  std::string message;
  std::array<SearchResult, 2> anchors;  ///< lexicographic optimum of f1 (then f2) and of f2 (then f1)
  Normalisation normalisation;  ///< ideal from each anchor's first stage, nadir from the other anchor,
                                ///< widened to the archive's extremes if the archive beats an anchor
  bool anchors_widened = false;  ///< the archive held points beyond an anchor (see normalisation)
  std::vector<SubproblemResult> sweep;  ///< in sub-problem order
  /// Every evaluation in a thread-count-independent order: the initial design (task -3, in sample
  /// order), anchor 1 (task -1), anchor 2 (task -2), then sub-problem k (task k) in k order.
  std::vector<Record> history;
  std::size_t initial_samples = 0;   ///< the first records of history that are the initial design
  std::vector<std::size_t> archive;  ///< indices into history of the non-dominated feasible records
  double hypervolume = 0;            ///< of the archive, normalised objectives, against reference
  double hypervolume_sweep = 0;      ///< of the anchors and the sweep's returned points only
  Point2 reference{1.1, 1.1};
  long evaluations = 0;  ///< fresh evaluations of the caller's function
  long cache_hits = 0;
};

/// Front of objectives (i, j) of `problem` under its constraints.
ParetoResult pareto_front(const Problem& problem, std::array<std::size_t, 2> objectives,
                          const ParetoOptions& options, EvaluationCache* cache = nullptr,
                          const ParetoProgressFn& progress = {});

/// Non-dominated feasible records of `records` (indices, sorted by objective i) and their normalised
/// hypervolume; helpers for callers that re-evaluate a front at another fidelity.
std::vector<std::size_t> archive_of(const Problem& problem, const std::vector<Record>& records,
                                    std::array<std::size_t, 2> objectives, double tol);
double normalised_hypervolume(const std::vector<Record>& records,
                              const std::vector<std::size_t>& members,
                              std::array<std::size_t, 2> objectives, const Normalisation& norm,
                              Point2 reference);

}  // namespace fgs::search
