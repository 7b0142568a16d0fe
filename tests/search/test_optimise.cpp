#include <gtest/gtest.h>

#include <cmath>

#include "search/optimise.hpp"

using namespace fgs::search;
using fgs::core::SolveStatus;

namespace {
// min (x-2)^2 + (y-1)^2  s.t.  x^2 - y <= 0,  x + y - 2 <= 0  on [-3, 3]^2: optimum (1, 1), f = 1.
Problem constrained_quadratic() {
  Problem p;
  p.variables = {{"x", -3, 3}, {"y", -3, 3}};
  p.constraint_count = 2;
  p.evaluate = [](std::span<const double> v) {
    Outcome o;
    o.objectives = {(v[0] - 2) * (v[0] - 2) + (v[1] - 1) * (v[1] - 1)};
    o.constraints = {v[0] * v[0] - v[1], v[0] + v[1] - 2};
    return o;
  };
  return p;
}

// Rotated, ill-conditioned quadratic valley with its minimum 0 at (0.3, -0.25).
Problem valley() {
  Problem p;
  p.variables = {{"x", -2, 2}, {"y", -1, 3}};
  p.evaluate = [](std::span<const double> v) {
    const double a = v[0] - 0.3, b = v[1] + 0.25;
    Outcome o;
    o.objectives = {a * a + 30 * (b - 0.8 * a) * (b - 0.8 * a)};
    return o;
  };
  return p;
}
}  // namespace

TEST(Algorithms, NamesRoundTrip) {
  for (const auto& name : algorithm_names()) {
    auto a = algorithm_from_name(name);
    ASSERT_TRUE(a) << name;
    EXPECT_EQ(name, to_string(*a));
  }
  EXPECT_FALSE(algorithm_from_name("simplex"));
}

TEST(Optimise, EveryAlgorithmMinimisesUnconstrainedValley) {
  const Problem p = valley();
  for (const auto& name : algorithm_names()) {
    SearchOptions o;
    o.algorithm = *algorithm_from_name(name);
    o.local = Algorithm::kBobyqa;
    o.max_evaluations = is_global(o.algorithm) ? 6000 : 3000;
    o.xtol_rel = 1e-8;
    const SearchResult r = minimise(p, 0, o);
    ASSERT_NE(r.status, SolveStatus::kInfeasible) << name << ": " << r.message;
    // The budget counts new points; requests (revisits included) are capped.
    EXPECT_LE(r.new_points, o.max_evaluations + 1) << name;
    EXPECT_LE(r.evaluations, kRequestCapFactor * o.max_evaluations + 1) << name;
    EXPECT_LT(r.best_value, is_global(o.algorithm) ? 1e-3 : 1e-8) << name << " " << r.message;
  }
}

TEST(Optimise, ConstrainedQuadraticThroughEachConstraintRoute) {
  const Problem p = constrained_quadratic();
  for (const auto& name : algorithm_names()) {
    SearchOptions o;
    o.algorithm = *algorithm_from_name(name);
    o.max_evaluations = is_global(o.algorithm) ? 8000 : 3000;
    o.xtol_rel = 1e-8;
    o.constraint_tol = 1e-6;
    const SearchResult r = minimise(p, 0, o);
    ASSERT_NE(r.status, SolveStatus::kInfeasible) << name << ": " << r.message;
    // The returned best always passes the re-check, whatever NLopt reported.
    EXPECT_TRUE(r.best.feasible(p, o.constraint_tol)) << name;
    const double tol = is_global(o.algorithm) ? 0.1 : 1e-3;
    EXPECT_NEAR(r.best.x[0], 1.0, tol) << name << " " << r.message;
    EXPECT_NEAR(r.best.x[1], 1.0, tol) << name;
    EXPECT_NEAR(r.best_value, 1.0, is_global(o.algorithm) ? 0.1 : 1e-4) << name;
  }
}

TEST(Optimise, InfeasibleConstraintsGiveInfeasibleStatusNotACrash) {
  Problem p;
  p.variables = {{"x", -2, 2}, {"y", -2, 2}};
  p.constraint_count = 2;
  p.evaluate = [](std::span<const double> v) {
    const double r2 = v[0] * v[0] + v[1] * v[1];
    Outcome o;
    o.objectives = {v[0]};
    o.constraints = {1 - r2, r2 - 0.25};  // r >= 1 and r <= 0.5: empty
    return o;
  };
  for (Algorithm a : {Algorithm::kCobyla, Algorithm::kIsres, Algorithm::kAuglag}) {
    SearchOptions o;
    o.algorithm = a;
    o.max_evaluations = 500;
    const SearchResult r = minimise(p, 0, o);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << to_string(a);
    EXPECT_FALSE(r.best.feasible(p, o.constraint_tol));
    EXPECT_FALSE(r.best.x.empty());  // least violating point
  }
}

TEST(Optimise, FailedEvaluationsAreRecordedAndAvoided) {
  // Larger x is better, but a design with x > 0.6 "cannot be built".
  Problem p;
  p.variables = {{"x", 0, 1}, {"y", 0, 1}};
  p.evaluate = [](std::span<const double> v) {
    Outcome o;
    if (v[0] > 0.6) {
      o.ok = false;
      o.reason = "porosity closure failed";
      return o;
    }
    o.objectives = {-v[0] + (v[1] - 0.3) * (v[1] - 0.3)};
    return o;
  };
  SearchOptions o;
  o.algorithm = Algorithm::kCobyla;
  o.max_evaluations = 400;
  const SearchResult r = minimise(p, 0, o);
  ASSERT_NE(r.status, SolveStatus::kInfeasible);
  int failed = 0;
  for (const auto& rec : r.history) failed += !rec.outcome.ok;
  EXPECT_GT(failed, 0);
  EXPECT_TRUE(r.best.outcome.ok);
  EXPECT_LE(r.best.x[0], 0.6);
  EXPECT_GT(r.best.x[0], 0.5);
}

TEST(Optimise, WrongSizedOutcomeIsAFailedEvaluation) {
  Problem p;
  p.variables = {{"x", 0, 1}};
  p.objective_count = 2;
  p.evaluate = [](std::span<const double>) {
    Outcome o;
    o.objectives = {1.0};
    return o;
  };
  Evaluator ev(p, nullptr);
  const double x = 0.5;
  const Record r = ev.evaluate(std::span<const double>(&x, 1), 0);
  EXPECT_FALSE(r.outcome.ok);
  EXPECT_NE(r.outcome.reason.find("expected 2"), std::string::npos);
}

TEST(Optimise, BudgetIsRespected) {
  const Problem p = valley();
  SearchOptions o;
  o.algorithm = Algorithm::kNelderMead;
  o.max_evaluations = 37;
  const SearchResult r = minimise(p, 0, o);
  EXPECT_LE(r.evaluations, 38);  // the budget plus at most the re-check of NLopt's returned point
  EXPECT_EQ(r.status, SolveStatus::kNotConverged);
}

TEST(Optimise, InvalidOptionsAreReportedNotThrown) {
  SearchOptions o;
  o.max_evaluations = 0;
  const SearchResult r = minimise(valley(), 0, o);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_NE(r.message.find("max_evaluations"), std::string::npos);
}

TEST(Optimise, ExceptionFromEvaluationPropagates) {
  Problem p = valley();
  int calls = 0;
  p.evaluate = [&calls](std::span<const double>) -> Outcome {
    if (++calls == 5) throw std::runtime_error("interrupted");
    Outcome o;
    o.objectives = {1.0};
    return o;
  };
  EXPECT_THROW(minimise(p, 0, SearchOptions{}), std::runtime_error);
}
