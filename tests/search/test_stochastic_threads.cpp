// NLopt's stochastic algorithms (CRS2, ISRES, MLSL) draw from a random generator. The front must not
// depend on the thread count: each sub-problem seeds the generator on the thread that runs it, so two
// chains running at once must not share one random stream. The evaluation sleeps briefly so that the
// chains really overlap at 2 threads (a shared generator would then interleave their draws).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "analytic.hpp"
#include "search/pareto.hpp"

using namespace fgs::search;
using fgs::core::SolveStatus;
using fgs::search::testing::two_objective;

namespace {

Problem slow_problem(bool convex) {
  Problem p = two_objective(convex);
  const EvaluateFn inner = p.evaluate;
  p.evaluate = [inner](std::span<const double> x) {
    std::this_thread::sleep_for(std::chrono::microseconds(30));
    return inner(x);
  };
  return p;
}

ParetoOptions stochastic_options(Algorithm algorithm, std::uint64_t seed, int threads) {
  ParetoOptions o;
  o.method = Scalarisation2::kEpsilonConstraint;
  o.subproblems = 6;
  o.chains = 3;
  for (SearchOptions* s : {&o.anchor_search, &o.sweep_search}) {
    s->algorithm = algorithm;
    s->local = Algorithm::kCobyla;
    s->seed = seed;
  }
  o.anchor_search.max_evaluations = 160;
  o.sweep_search.max_evaluations = 60;
  o.threads = threads;
  return o;
}

void expect_same_run(const ParetoResult& a, const ParetoResult& b, const char* name) {
  ASSERT_EQ(a.history.size(), b.history.size()) << name;
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    ASSERT_EQ(a.history[i].x, b.history[i].x) << name << " record " << i;
    ASSERT_EQ(a.history[i].task, b.history[i].task) << name << " record " << i;
    ASSERT_EQ(a.history[i].outcome.objectives, b.history[i].outcome.objectives) << name << " " << i;
  }
  ASSERT_EQ(a.archive, b.archive) << name;
  for (std::size_t k = 0; k < a.sweep.size(); ++k)
    EXPECT_EQ(a.sweep[k].search.best.x, b.sweep[k].search.best.x) << name << " sub-problem " << k;
  EXPECT_EQ(a.hypervolume, b.hypervolume) << name;
  EXPECT_EQ(a.evaluations + a.cache_hits, b.evaluations + b.cache_hits) << name;
}

}  // namespace

TEST(StochasticAlgorithms, SameFrontAtOneAndTwoThreads) {
  for (Algorithm algorithm : {Algorithm::kCrs2, Algorithm::kIsres, Algorithm::kMlsl}) {
    const char* name = to_string(algorithm);
    const Problem p = slow_problem(false);
    const ParetoResult one = pareto_front(p, {0, 1}, stochastic_options(algorithm, 7, 1));
    const ParetoResult two = pareto_front(p, {0, 1}, stochastic_options(algorithm, 7, 2));
    ASSERT_NE(one.status, SolveStatus::kInfeasible) << name << ": " << one.message;
    ASSERT_GT(one.history.size(), 200u) << name;
    EXPECT_GT(one.hypervolume, 0.3) << name;  // the runs did search, not stop at once
    expect_same_run(one, two, name);
  }
}

TEST(StochasticAlgorithms, SeedChangesTheRandomSearch) {
  // The comparison above would pass trivially if the seed were ignored and every run drew the same
  // stream by accident of a fixed default; the seed must change CRS2's and ISRES's points.
  for (Algorithm algorithm : {Algorithm::kCrs2, Algorithm::kIsres}) {
    const Problem p = two_objective(true);
    const ParetoResult a = pareto_front(p, {0, 1}, stochastic_options(algorithm, 7, 2));
    const ParetoResult b = pareto_front(p, {0, 1}, stochastic_options(algorithm, 8, 2));
    ASSERT_FALSE(a.history.empty());
    ASSERT_FALSE(b.history.empty());
    bool differs = a.history.size() != b.history.size();
    for (std::size_t i = 0; !differs && i < a.history.size(); ++i)
      differs = a.history[i].x != b.history[i].x;
    EXPECT_TRUE(differs) << to_string(algorithm);
  }
}

TEST(StochasticAlgorithms, RepeatedRunsOnTwoThreadsAgree) {
  // Three runs at 2 threads give the same history: the overlap of the chains differs from run to run.
  const Problem p = slow_problem(true);
  const ParetoResult first = pareto_front(p, {0, 1}, stochastic_options(Algorithm::kIsres, 3, 2));
  for (int repeat = 0; repeat < 2; ++repeat) {
    const ParetoResult again = pareto_front(p, {0, 1}, stochastic_options(Algorithm::kIsres, 3, 2));
    expect_same_run(first, again, "isres repeat");
  }
}
