#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "analytic.hpp"
#include "search/pareto.hpp"

using namespace fgs::search;
using fgs::core::SolveStatus;
using fgs::search::testing::exact_hypervolume;
using fgs::search::testing::two_objective;

namespace {
ParetoOptions sweep_options(Scalarisation2 method, int subproblems) {
  ParetoOptions o;
  o.method = method;
  o.subproblems = subproblems;
  o.chains = 4;
  o.anchor_search.max_evaluations = 300;
  o.sweep_search.max_evaluations = 150;
  o.sweep_search.xtol_rel = 1e-7;
  o.threads = 2;
  return o;
}
}  // namespace

TEST(Pareto, AnchorsGiveIdealAndNadir) {
  const Problem p = two_objective(true);
  const ParetoResult r = pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 4));
  ASSERT_NE(r.status, SolveStatus::kInfeasible) << r.message;
  EXPECT_NEAR(r.normalisation.ideal[0], 0.0, 1e-4);
  EXPECT_NEAR(r.normalisation.ideal[1], 0.0, 1e-4);
  EXPECT_NEAR(r.normalisation.nadir[0], 1.0, 1e-3);
  // f2 = 1 - sqrt(f1) is steep at the anchor: f1 within 1e-6 of 0 still moves f2 by ~1e-3.
  EXPECT_NEAR(r.normalisation.nadir[1], 1.0, 3e-3);
}

TEST(Pareto, EpsilonConstraintRecoversConvexAndNonConvexFronts) {
  for (bool convex : {true, false}) {
    const Problem p = two_objective(convex);
    const ParetoResult r =
        pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 40));
    ASSERT_NE(r.status, SolveStatus::kInfeasible) << r.message;
    const double exact = exact_hypervolume(convex);
    EXPECT_NEAR(r.hypervolume / exact, 1.0, 0.02) << (convex ? "convex" : "non-convex");
    // The 42 returned points alone (anchors + sweep) lose the staircase corners: about 1/(2K).
    EXPECT_NEAR(r.hypervolume_sweep / exact, 1.0, 0.03) << (convex ? "convex" : "non-convex");
    // Each sweep point lies on the true front and meets its epsilon bound.
    for (const auto& sub : r.sweep) {
      ASSERT_NE(sub.search.status, SolveStatus::kInfeasible);
      const auto& f = sub.search.best.outcome.objectives;
      const double front = convex ? 1 - std::sqrt(f[0]) : 1 - f[0] * f[0];
      EXPECT_NEAR(f[1], front, 2e-3) << "k=" << sub.index << " " << sub.search.message << " x "
                                     << sub.search.best.x[0] << " " << sub.search.best.x[1] << " "
                                     << convex;
      EXPECT_LE(r.normalisation.normalise(1, f[1]), sub.parameter + 1e-5);
    }
  }
}

TEST(Pareto, WeightedSumMissesTheNonConvexPart) {
  const Problem p = two_objective(false);
  const ParetoResult ws = pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kWeightedSum, 40));
  const ParetoResult eps =
      pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 40));
  ASSERT_NE(ws.status, SolveStatus::kInfeasible) << ws.message;
  // The weighted sum's optima sit at the two ends of a concave front.
  int interior = 0;
  for (const auto& sub : ws.sweep) {
    const double f1 = sub.search.best.outcome.objectives[0];
    interior += f1 > 0.05 && f1 < 0.95;
  }
  EXPECT_LE(interior, 2);
  const double exact = exact_hypervolume(false);
  EXPECT_LT(ws.hypervolume_sweep / exact, 0.6);
  EXPECT_GT(eps.hypervolume_sweep / exact, 0.97);
  // On the convex problem the weighted sum does fine.
  const ParetoResult ws_convex =
      pareto_front(two_objective(true), {0, 1}, sweep_options(Scalarisation2::kWeightedSum, 40));
  EXPECT_GT(ws_convex.hypervolume_sweep / exact_hypervolume(true), 0.95);
}

TEST(Pareto, AugmentedTchebycheffRecoversNonConvexFront) {
  const Problem p = two_objective(false);
  const ParetoResult r = pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kTchebycheff, 40));
  ASSERT_NE(r.status, SolveStatus::kInfeasible) << r.message;
  EXPECT_NEAR(r.hypervolume / exact_hypervolume(false), 1.0, 0.02);
}

TEST(Pareto, ArchiveHoldsEveryNonDominatedEvaluation) {
  const Problem p = two_objective(false);
  const ParetoResult r =
      pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 8));
  ASSERT_FALSE(r.archive.empty());
  // No history record dominates an archive member, and the archive is sorted by f1.
  for (std::size_t a = 0; a < r.archive.size(); ++a) {
    const auto& fa = r.history[r.archive[a]].outcome.objectives;
    if (a) {
      EXPECT_LT(r.history[r.archive[a - 1]].outcome.objectives[0], fa[0]);
    }
    for (const auto& rec : r.history) {
      const auto& f = rec.outcome.objectives;
      EXPECT_FALSE(f[0] <= fa[0] && f[1] <= fa[1] && (f[0] < fa[0] || f[1] < fa[1]));
    }
  }
  // The archive is at least as good as the sweep's returned points alone.
  EXPECT_GE(r.hypervolume, r.hypervolume_sweep - 1e-12);
  EXPECT_GT(r.archive.size(), r.sweep.size());
}

TEST(Pareto, ConstrainedFrontRespectsConstraint) {
  // Non-convex front cut by x1 <= 0.7: the front ends at f1 = 0.7.
  Problem p = two_objective(false);
  auto inner = p.evaluate;
  p.constraint_count = 1;
  p.evaluate = [inner](std::span<const double> x) {
    Outcome o = inner(x);
    o.constraints = {x[0] - 0.7};
    return o;
  };
  const ParetoResult r =
      pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 20));
  ASSERT_NE(r.status, SolveStatus::kInfeasible) << r.message;
  EXPECT_NEAR(r.normalisation.nadir[0], 0.7, 1e-3);
  EXPECT_NEAR(r.normalisation.ideal[1], 1 - 0.49, 1e-3);
  for (std::size_t i : r.archive) EXPECT_LE(r.history[i].x[0], 0.7 + 1e-6);
}

TEST(Pareto, SameFrontWhateverTheThreadCount) {
  const Problem p = two_objective(false);
  ParetoOptions o = sweep_options(Scalarisation2::kEpsilonConstraint, 12);
  o.threads = 1;
  const ParetoResult one = pareto_front(p, {0, 1}, o);
  o.threads = 4;
  const ParetoResult four = pareto_front(p, {0, 1}, o);
  ASSERT_EQ(one.history.size(), four.history.size());
  ASSERT_EQ(one.archive, four.archive);
  for (std::size_t i = 0; i < one.history.size(); ++i) {
    ASSERT_EQ(one.history[i].x, four.history[i].x) << i;
    ASSERT_EQ(one.history[i].outcome.objectives, four.history[i].outcome.objectives) << i;
  }
  EXPECT_EQ(one.hypervolume, four.hypervolume);
}

TEST(Pareto, ProgressReportsEvaluationsAndHypervolume) {
  const Problem p = two_objective(true);
  long last_evaluations = 0;
  double last_hv = 0;
  int calls = 0;
  const ParetoResult r = pareto_front(p, {0, 1}, sweep_options(Scalarisation2::kEpsilonConstraint, 6),
                                      nullptr, [&](const ParetoProgress& s) {
                                        ++calls;
                                        EXPECT_GE(s.evaluations, last_evaluations);
                                        last_evaluations = s.evaluations;
                                        if (s.normalised) last_hv = s.hypervolume;
                                      });
  EXPECT_EQ(calls, r.evaluations + r.cache_hits);
  EXPECT_NEAR(last_hv, r.hypervolume, 0.02);
}

TEST(Pareto, LatinHypercubeHasOnePointPerStratum) {
  Problem p = two_objective(true);
  p.variables.push_back({"x3", -2.0, 3.0});
  for (int count : {1, 5, 13}) {
    const auto xs = latin_hypercube(p, count, 7);
    ASSERT_EQ(xs.size(), static_cast<std::size_t>(count));
    for (std::size_t d = 0; d < p.variables.size(); ++d) {
      const Variable& v = p.variables[d];
      std::vector<int> hits(count, 0);
      for (const auto& x : xs) {
        ASSERT_EQ(x.size(), p.variables.size());
        ASSERT_GE(x[d], v.lower);
        ASSERT_LT(x[d], v.upper);
        ++hits[static_cast<int>((x[d] - v.lower) / (v.upper - v.lower) * count)];
      }
      for (int h : hits) EXPECT_EQ(h, 1) << "count " << count << " variable " << d;
    }
  }
  EXPECT_EQ(latin_hypercube(p, 5, 7), latin_hypercube(p, 5, 7));
  EXPECT_NE(latin_hypercube(p, 5, 7), latin_hypercube(p, 5, 8));
  EXPECT_TRUE(latin_hypercube(p, 0, 7).empty());
}

TEST(Pareto, InitialDesignIsEvaluatedFirstAndFeedsTheArchive) {
  const Problem p = two_objective(false);
  ParetoOptions o = sweep_options(Scalarisation2::kEpsilonConstraint, 4);
  o.anchor_search.max_evaluations = 6;
  o.sweep_search.max_evaluations = 4;
  o.chains = 2;
  o.seed = 3;
  EXPECT_EQ(initial_sample_count(o, 2), 5);  // default 2 * variables + 1
  o.initial_samples = 9;
  const ParetoResult r = pareto_front(p, {0, 1}, o);
  ASSERT_NE(r.status, SolveStatus::kInfeasible) << r.message;
  const auto lhs = latin_hypercube(p, 9, 3);
  ASSERT_EQ(r.initial_samples, 9u);
  ASSERT_GE(r.history.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(r.history[i].x, lhs[i]) << i;
    EXPECT_EQ(r.history[i].task, -3);
  }
  // Every sample is in the archive or dominated by (or equal to) an archive member.
  for (std::size_t i = 0; i < 9; ++i) {
    const auto& f = r.history[i].outcome.objectives;
    bool covered = false;
    for (std::size_t a : r.archive) {
      const auto& g = r.history[a].outcome.objectives;
      covered = covered || (g[0] <= f[0] && g[1] <= f[1]);
    }
    EXPECT_TRUE(covered) << i;
  }
  // With a budget this small, some archive members are samples (the sweep cannot beat all of them).
  // The budget counts them: fresh evaluations = distinct points of the whole history.
  std::set<std::vector<double>> distinct;
  for (const auto& h : r.history) distinct.insert(h.x);
  EXPECT_EQ(r.evaluations, static_cast<long>(distinct.size()));
  // The anchors start from the best sample of their objective: their first request is that point.
  std::size_t best0 = 0, best1 = 0;
  for (std::size_t i = 1; i < 9; ++i) {
    if (r.history[i].outcome.objectives[0] < r.history[best0].outcome.objectives[0]) best0 = i;
    if (r.history[i].outcome.objectives[1] < r.history[best1].outcome.objectives[1]) best1 = i;
  }
  EXPECT_EQ(r.anchors[0].history.front().x, lhs[best0]);
  EXPECT_EQ(r.anchors[1].history.front().x, lhs[best1]);
  // The two chains start from different points.
  ASSERT_EQ(r.sweep.size(), 4u);
  EXPECT_NE(r.sweep[0].search.history.front().x, r.sweep[2].search.history.front().x);

  // Off: no sample, the anchors start at the box centre.
  o.initial_samples = 0;
  const ParetoResult off = pareto_front(p, {0, 1}, o);
  EXPECT_EQ(off.initial_samples, 0u);
  EXPECT_EQ(off.anchors[0].history.front().x, (std::vector<double>{0.5, 0.5}));
}

TEST(Pareto, InvalidObjectivesReported) {
  const ParetoResult r = pareto_front(two_objective(true), {0, 0}, ParetoOptions{});
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_FALSE(r.message.empty());
}

// The options own their ranges: every broken rule names the member (nested ones dotted).
TEST(Pareto, OptionsNameTheKeyOfTheFirstBrokenRule) {
  EXPECT_TRUE(SearchOptions{}.validate().ok());
  EXPECT_TRUE(ParetoOptions{}.validate().ok());
  struct Case {
    void (*breaks)(ParetoOptions&);
    const char* key;
  };
  for (const Case& c : {
           Case{[](ParetoOptions& o) { o.subproblems = 1001; }, "subproblems"},
           Case{[](ParetoOptions& o) { o.chains = 0; }, "chains"},
           Case{[](ParetoOptions& o) { o.augmentation = 0.6; }, "augmentation"},
           Case{[](ParetoOptions& o) { o.anchor_tolerance = -1; }, "anchor_tolerance"},
           Case{[](ParetoOptions& o) { o.reference = {1.1, 1.0}; }, "reference[1]"},
           Case{[](ParetoOptions& o) { o.initial_samples = -2; }, "initial_samples"},
           Case{[](ParetoOptions& o) { o.anchor_search.max_evaluations = 0; }, "anchor_search.max_evaluations"},
           Case{[](ParetoOptions& o) { o.sweep_search.initial_step = 0; }, "sweep_search.initial_step"},
           Case{[](ParetoOptions& o) { o.sweep_search.restarts = 101; }, "sweep_search.restarts"},
           Case{[](ParetoOptions& o) { o.sweep_search.local = Algorithm::kDirect; }, "sweep_search.local"},
           Case{[](ParetoOptions& o) { o.sweep_search.seed = fgs::core::kMaxSeed + 1; }, "sweep_search.seed"},
       }) {
    ParetoOptions o;
    c.breaks(o);
    const fgs::core::Violation v = o.validate();
    EXPECT_EQ(v.key, c.key);
    EXPECT_FALSE(v.value.empty()) << c.key;
    EXPECT_FALSE(v.rule.empty()) << c.key;
    // The drivers refuse such options with the rule instead of running.
    const ParetoResult r = pareto_front(two_objective(false), {0, 1}, o);
    EXPECT_EQ(r.status, SolveStatus::kInfeasible) << c.key;
    EXPECT_NE(r.message.find(c.key), std::string::npos) << r.message;
  }
}
