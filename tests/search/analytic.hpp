#pragma once
// Analytic test problems with known Pareto fronts (two variables in [0, 1]^2, both objectives
// minimised). On the front x2 = 0 and, with ideal (0, 0) and nadir (1, 1):
//   convex      f2 = 1 - sqrt(f1)   normalised hypervolume to (1.1, 1.1): 1.21 - 1/3
//   non-convex  f2 = 1 - f1^2                                              1.21 - 2/3
#include <atomic>
#include <cmath>

#include "search/problem.hpp"

namespace fgs::search::testing {

inline Problem two_objective(bool convex, std::atomic<long>* calls = nullptr) {
  Problem p;
  p.variables = {{"x1", 0, 1}, {"x2", 0, 1}};
  p.objective_count = 2;
  p.evaluate = [convex, calls](std::span<const double> x) {
    if (calls) calls->fetch_add(1);
    const double f1 = x[0];
    const double g = 1 + 9 * x[1];
    const double r = f1 / g;
    Outcome o;
    o.objectives = {f1, convex ? g * (1 - std::sqrt(r)) : g * (1 - r * r)};
    return o;
  };
  return p;
}

inline double exact_hypervolume(bool convex) { return 1.21 - (convex ? 1.0 / 3.0 : 2.0 / 3.0); }

}  // namespace fgs::search::testing
