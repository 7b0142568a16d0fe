// Area under the ingrowth curve (trapezoid rule over days 0..horizon): rewards early ingrowth too.
#include <cmath>

#include "objectives/objective.hpp"

namespace fgs::objectives {
namespace {
double area(const evaluate::Evaluation& e) {
  const auto& v = e.ingrowth_percent;
  if (v.size() < 2) return std::nan("");
  double sum = 0;
  for (std::size_t d = 1; d < v.size(); ++d) sum += 0.5 * (v[d - 1] + v[d]);  // one-day steps
  return sum;
}
const bool registered = register_objective({
    "ingrowth_auc", "% day", Sense::kMaximise,
    "area under the mature-bone ingrowth curve over days 0..horizon (trapezoid rule)", area});
}  // namespace
}  // namespace fgs::objectives
