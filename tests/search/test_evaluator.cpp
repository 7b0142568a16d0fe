// The evaluator evaluates a point once even when two threads ask for it at the same time (two anchors
// start from the same point), and a failed evaluation does not leave the point claimed.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "search/evaluator.hpp"

using namespace fgs::search;

namespace {
Problem slow_counting_problem(std::atomic<int>* calls, bool throw_first = false) {
  Problem p;
  p.variables = {{"x", 0, 1}};
  p.objective_count = 1;
  p.evaluate = [calls, throw_first](std::span<const double> x) {
    const int n = calls->fetch_add(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (throw_first && n == 0) throw std::runtime_error("first call fails");
    Outcome o;
    o.objectives = {x[0] * x[0]};
    return o;
  };
  return p;
}
}  // namespace

TEST(Evaluator, ConcurrentRequestsForOnePointEvaluateItOnce) {
  std::atomic<int> calls{0};
  const Problem p = slow_counting_problem(&calls);
  Evaluator ev(p, nullptr);
  const double x[] = {0.5};
  Record a, b;
  std::thread t1([&] { a = ev.evaluate(x, 1); });
  std::thread t2([&] { b = ev.evaluate(x, 2); });
  t1.join();
  t2.join();
  EXPECT_EQ(calls.load(), 1);
  EXPECT_EQ(ev.evaluations(), 1);
  EXPECT_EQ(ev.cache_hits(), 1);
  EXPECT_EQ(a.outcome.objectives, b.outcome.objectives);
  EXPECT_NE(a.cached, b.cached);  // one evaluated, the other waited for it
  EXPECT_EQ(a.task, 1);
  EXPECT_EQ(b.task, 2);
}

TEST(Evaluator, DifferentPointsRunConcurrently) {
  std::atomic<int> calls{0};
  const Problem p = slow_counting_problem(&calls);
  Evaluator ev(p, nullptr);
  const double x1[] = {0.25}, x2[] = {0.75};
  std::thread t1([&] { ev.evaluate(x1, 0); });
  std::thread t2([&] { ev.evaluate(x2, 0); });
  t1.join();
  t2.join();
  EXPECT_EQ(calls.load(), 2);
  EXPECT_EQ(ev.evaluations(), 2);
  EXPECT_EQ(ev.cache_hits(), 0);
}

TEST(Evaluator, ExceptionReleasesThePoint) {
  std::atomic<int> calls{0};
  const Problem p = slow_counting_problem(&calls, true);
  Evaluator ev(p, nullptr);
  const double x[] = {0.5};
  EXPECT_THROW(ev.evaluate(x, 0), std::runtime_error);
  const Record r = ev.evaluate(x, 0);  // would block for ever if the claim were kept
  EXPECT_FALSE(r.cached);
  EXPECT_EQ(r.outcome.objectives[0], 0.25);
  EXPECT_EQ(calls.load(), 2);
}
