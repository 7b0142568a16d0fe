#pragma once
/// A search problem as data: bounded variables and a vector-valued evaluation. The search module knows
/// nothing about what is evaluated; every objective is minimised and every constraint is g(x) <= 0.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>
#include "core/violation.hpp"

namespace fgs::search {

/// One design variable with finite bounds [lower, upper] (caller's units).
struct Variable {
  std::string name;
  double lower = 0;
  double upper = 1;
};

/// What the caller's function returns for one point. An evaluation that failed (ok = false, e.g. a
/// design that cannot be built) is recorded with its reason and treated as infeasible, never a crash.
struct Outcome {
  bool ok = true;
  std::string reason;               ///< why ok is false; empty otherwise
  std::vector<double> objectives;   ///< size Problem::objective_count, all minimised
  std::vector<double> constraints;  ///< size Problem::constraint_count, feasible when <= 0
  double time_s = 0;                ///< wall time of the evaluation [s] (filled by the search if 0)
};

/// Evaluate one point x (size = variable count). Must be thread-safe and deterministic for a given x:
/// sub-problems run concurrently and a cached result stands in for a fresh one.
using EvaluateFn = std::function<Outcome(std::span<const double> x)>;
/// Cache key for a point x; the default is the exact bit pattern of x (default_key).
using KeyFn = std::function<std::string(std::span<const double> x)>;

struct Problem {
  std::vector<Variable> variables;
  std::size_t objective_count = 1;
  std::size_t constraint_count = 0;
  EvaluateFn evaluate;
  KeyFn key;  ///< empty: default_key
  /// Optional cheap test (well under an evaluation's cost; thread-safe) that x can be evaluated at
  /// all, e.g. that a design's porosity closure has a solution. The Bayesian search proposes only
  /// points that pass it (its initial design excepted); empty: every point of the box.
  std::function<bool(std::span<const double> x)> admissible;
  /// The first rule broken, if any (bounds finite and ordered, evaluate set, ...).
  core::Violation validate() const;
};

/// Key made of the hexadecimal floating-point text of every component ("0x1.8p+0,0x0p+0").
std::string default_key(std::span<const double> x);

/// One evaluation as recorded in a search history.
struct Record {
  std::vector<double> x;  ///< the point, size = variable count
  Outcome outcome;
  bool cached = false;    ///< served from the evaluation cache instead of evaluated
  int task = 0;           ///< which (sub-)problem asked for it (see the driver's documentation)
  /// ok, sizes as declared and every constraint <= tol.
  bool feasible(const Problem& problem, double tol) const;
  /// Sum of positive constraint values (0 when feasible; +inf when the evaluation failed).
  double violation(const Problem& problem) const;
};

}  // namespace fgs::search
