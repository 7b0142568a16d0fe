// A run warm-started where an earlier run of its chain ended re-asks for points the chain has seen
// (COBYLA's first simplex around the same start): with the chain's known points those cost no budget,
// so each run of a small-budget sweep still explores new points.
#include <gtest/gtest.h>

#include <set>

#include "search/optimise.hpp"

using namespace fgs::search;

namespace {
Problem bowl() {
  Problem p;
  p.variables = {{"x", -2, 2}, {"y", -2, 2}, {"z", -2, 2}};
  p.objective_count = 1;
  p.evaluate = [](std::span<const double> x) {
    Outcome o;
    o.objectives = {(x[0] - 0.7) * (x[0] - 0.7) + 2 * (x[1] + 0.3) * (x[1] + 0.3) + x[2] * x[2]};
    return o;
  };
  return p;
}
Scalarisation first_objective() {
  Scalarisation s;
  s.objective = [](const Outcome& o) { return o.objectives[0]; };
  return s;
}
std::set<std::vector<double>> points(const SearchResult& r) {
  std::set<std::vector<double>> out;
  for (const auto& rec : r.history) out.insert(rec.x);
  return out;
}
}  // namespace

TEST(KnownPoints, RestartAtTheSameStartSpendsItsBudgetOnNewPoints) {
  const Problem p = bowl();
  SearchOptions o;
  o.max_evaluations = 5;
  o.restarts = 0;
  o.initial_step = 0.2;
  const std::vector<double> x0 = {0, 0, 0};
  const Scalarisation s = first_objective();

  // Without a shared set the second run walks the same first points again: nothing new.
  {
    Evaluator ev(p, nullptr);
    const SearchResult a = minimise_scalar(ev, s, o, x0, 0);
    const SearchResult b = minimise_scalar(ev, s, o, x0, 1);
    EXPECT_EQ(points(a), points(b));
    EXPECT_EQ(ev.evaluations(), static_cast<long>(points(a).size()));
  }
  // With the chain's known points the second run gets its five new points.
  {
    Evaluator ev(p, nullptr);
    KnownPoints known;
    const SearchResult a = minimise_scalar(ev, s, o, x0, 0, &known);
    const SearchResult b = minimise_scalar(ev, s, o, x0, 1, &known);
    EXPECT_EQ(a.new_points, 5);
    EXPECT_EQ(b.new_points, 5);
    EXPECT_EQ(ev.evaluations(), 10);
    EXPECT_EQ(known.size(), 10u);
    EXPECT_LE(b.evaluations, kRequestCapFactor * o.max_evaluations);
    EXPECT_GT(b.evaluations, b.new_points);  // it did re-ask for known points, for free
    EXPECT_LE(b.best_value, a.best_value);
  }
}

TEST(KnownPoints, RequestsAreCappedWhenARunOnlyRevisits) {
  // Every point is already known: the run must still end, after the request cap.
  Problem p = bowl();
  p.variables = {{"x", 0, 0}, {"y", 0, 0}, {"z", 0, 0}};  // a single point
  SearchOptions o;
  o.max_evaluations = 3;
  o.restarts = 2;
  KnownPoints known = {{0.0, 0.0, 0.0}};
  Evaluator ev(p, nullptr);
  const SearchResult r = minimise_scalar(ev, first_objective(), o, {}, 0, &known);
  EXPECT_EQ(r.new_points, 0);
  EXPECT_LE(r.evaluations, kRequestCapFactor * o.max_evaluations + 1);
}
