#pragma once
/// Single-objective search with NLopt: local derivative-free (COBYLA, BOBYQA, Nelder-Mead) and global
/// (DIRECT, CRS2, ISRES, MLSL) algorithms selected by name, inequality constraints natively (COBYLA,
/// ISRES, DIRECT's constrained variant) or through an augmented Lagrangian (AUGLAG) around the others.
/// NLopt can report success at a point that violates the constraints, so every point it returns is
/// re-checked, and the result is the best feasible point of the whole run.
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/violation.hpp"
#include "search/evaluator.hpp"

namespace fgs::search {

enum class Algorithm { kCobyla, kBobyqa, kNelderMead, kDirect, kCrs2, kIsres, kMlsl, kAuglag };

/// Names as written in study files: cobyla, bobyqa, neldermead, direct, crs2, isres, mlsl, auglag.
std::optional<Algorithm> algorithm_from_name(std::string_view name);
const char* to_string(Algorithm algorithm);
std::vector<std::string> algorithm_names();
/// DIRECT, CRS2, ISRES and MLSL search the whole box and stop on the evaluation budget.
bool is_global(Algorithm algorithm);
/// COBYLA, ISRES and DIRECT (constrained variant) take constraints directly; AUGLAG is built for them;
/// the others are wrapped in AUGLAG when the problem has constraints.
bool handles_constraints(Algorithm algorithm);

struct SearchOptions {
  Algorithm algorithm = Algorithm::kCobyla;
  Algorithm local = Algorithm::kCobyla;  ///< subsidiary of MLSL and AUGLAG: cobyla, bobyqa or neldermead
  int max_evaluations = 200;             ///< budget: points new to the run (and to its `known` set,
                                         ///< see minimise_scalar) it may ask for; fresh evaluations
                                         ///< and hits of a persistent cache count alike
  double xtol_rel = 1e-6;                ///< NLopt relative tolerance on x
  double ftol_rel = 1e-10;               ///< NLopt relative tolerance on the objective
  double constraint_tol = 1e-6;          ///< g <= constraint_tol counts as feasible
  double initial_step = 0.1;             ///< local algorithms' first step, fraction of each range
  int restarts = 1;                      ///< local algorithms: restart from the best point (fresh
                                         ///< initial step) while that still improves it
  std::uint64_t seed = 1;                ///< NLopt's random seed (CRS2, ISRES, MLSL), <= core::kMaxSeed
  /// The first rule broken, if any (the one owner of these ranges; keys: the member names).
  core::Violation validate() const;
};

/// Value assigned to objective and constraints of a failed evaluation, so the optimiser moves away.
inline constexpr double kFailedValue = 1e6;

/// The scalar minimised by one run, built from an outcome, plus constraints of its own (e.g. the
/// epsilon bound of an epsilon-constraint sub-problem), feasible when <= 0.
struct Scalarisation {
  std::function<double(const Outcome&)> objective;
  std::size_t extra_constraint_count = 0;
  std::function<void(const Outcome&, std::span<double> g)> extra_constraints;
};

struct SearchResult {
  core::SolveStatus status = core::SolveStatus::kInfeasible;  ///< infeasible: no feasible point seen
  Record best;               ///< best feasible point (or least violating one when infeasible)
  double best_value = 0;     ///< the scalarised objective at best
  bool returned_point_feasible = false;  ///< NLopt's own returned point passed the re-check
  int nlopt_code = 0;        ///< nlopt_result of the run
  std::string message;       ///< how the run ended, in words
  long evaluations = 0;      ///< points this run asked for (fresh or cached, known ones included)
  long new_points = 0;       ///< of them, points that used the budget (not in `known` before)
  std::vector<Record> history;  ///< every point this run asked for, in order
};

/// Points a sequence of runs has already asked for (exact values).
using KnownPoints = std::set<std::vector<double>>;

/// Requests of one run are capped at this multiple of its budget (known points cost no budget, so a
/// run that keeps revisiting them still ends).
inline constexpr int kRequestCapFactor = 4;

/// Minimise a scalarisation from x0 (clamped into the bounds; empty: the box centre). `task` tags the
/// history records. `known` (optional) holds the points earlier runs of the caller's sequence asked
/// for, e.g. a warm-started chain of sub-problems: asking for one again costs no budget, so a run
/// restarted at the previous optimum does not spend its budget re-walking the same first simplex;
/// every point this run asks for is added. It must be filled in a thread-count-independent order
/// (never shared by concurrent runs) for the run to be deterministic. Without it the run keeps its
/// own set. Returns a status instead of throwing; an exception from the caller's function stops the
/// run and is rethrown.
SearchResult minimise_scalar(Evaluator& evaluator, const Scalarisation& scalar,
                             const SearchOptions& options, std::span<const double> x0, int task,
                             KnownPoints* known = nullptr);

/// Minimise objective `objective` of `problem` subject to its constraints.
SearchResult minimise(const Problem& problem, std::size_t objective, const SearchOptions& options,
                      EvaluationCache* cache = nullptr, std::span<const double> x0 = {});

/// True if the scalarisation's own constraints hold at `record` within tol.
bool extra_feasible(const Scalarisation& scalar, const Record& record, double tol);

}  // namespace fgs::search
