#include "search/problem.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace fgs::search {

core::Violation Problem::validate() const {
  if (variables.empty()) return {"variables", "[]", "at least one variable"};
  for (const auto& v : variables) {
    if (!std::isfinite(v.lower) || !std::isfinite(v.upper))
      return {"variables." + v.name, core::format_number(v.lower) + ".." + core::format_number(v.upper),
              "finite bounds"};
    if (!(v.lower < v.upper))
      return {"variables." + v.name, core::format_number(v.lower) + ".." + core::format_number(v.upper),
              "lower < upper"};
  }
  if (objective_count < 1) return {"objective_count", "0", "at least one objective"};
  if (!evaluate) return {"evaluate", "<empty>", "an evaluation function"};
  return {};
}

std::string default_key(std::span<const double> x) {
  std::string key;
  char buffer[64];
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::snprintf(buffer, sizeof buffer, "%a", x[i]);
    if (i) key += ',';
    key += buffer;
  }
  return key;
}

bool Record::feasible(const Problem& problem, double tol) const {
  if (!outcome.ok) return false;
  if (outcome.objectives.size() != problem.objective_count) return false;
  if (outcome.constraints.size() != problem.constraint_count) return false;
  for (double f : outcome.objectives)
    if (!std::isfinite(f)) return false;
  for (double g : outcome.constraints)
    if (!(g <= tol)) return false;
  return true;
}

double Record::violation(const Problem& problem) const {
  if (!outcome.ok || outcome.constraints.size() != problem.constraint_count)
    return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (double g : outcome.constraints) {
    if (std::isnan(g)) return std::numeric_limits<double>::infinity();
    if (g > 0) sum += g;
  }
  return sum;
}

}  // namespace fgs::search
