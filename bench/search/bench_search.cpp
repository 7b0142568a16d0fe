// bench_search: hypervolume of the epsilon-constraint search against random and Latin-hypercube
// sampling at an equal number of evaluations, on analytic two-objective problems with known fronts.
//
//   build/bench/search/bench_search                 all problems, default budgets
//   build/bench/search/bench_search --vars 6 --subproblems 12 --sweep-evals 40
//
// One line per (problem, method): key=value pairs, script-friendly. Hypervolumes are normalised with
// the exact ideal (0, 0) and nadir (1, 1) of the problems, reference point (1.1, 1.1); `ratio` is the
// hypervolume over the exact value of the continuous front.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "search/pareto.hpp"

using namespace fgs::search;

namespace {

// ZDT1-like (convex) and ZDT2-like (non-convex) with n variables: f1 = x1, g = 1 + 9 mean(x2..xn).
Problem zdt(bool convex, int n) {
  Problem p;
  for (int i = 0; i < n; ++i) p.variables.push_back({std::string("x") + std::to_string(i + 1), 0, 1});
  p.objective_count = 2;
  p.evaluate = [convex, n](std::span<const double> x) {
    double s = 0;
    for (int i = 1; i < n; ++i) s += x[i];
    const double g = 1 + 9 * (n > 1 ? s / (n - 1) : 0.0);
    const double r = x[0] / g;
    Outcome o;
    o.objectives = {x[0], convex ? g * (1 - std::sqrt(r)) : g * (1 - r * r)};
    return o;
  };
  return p;
}

double sample_hypervolume(const Problem& p, const std::vector<std::vector<double>>& xs) {
  std::vector<Point2> pts;
  for (const auto& x : xs) {
    const Outcome o = p.evaluate(x);
    pts.push_back({o.objectives[0], o.objectives[1]});
  }
  return hypervolume_2d(pts, {1.1, 1.1});
}

std::vector<std::vector<double>> random_points(int n, long count, std::uint64_t seed) {
  fgs::core::Rng rng(seed, 1);
  std::vector<std::vector<double>> xs(count, std::vector<double>(n));
  for (auto& x : xs)
    for (auto& v : x) v = rng.uniform();
  return xs;
}

std::vector<std::vector<double>> latin_hypercube(int n, long count, std::uint64_t seed) {
  fgs::core::Rng rng(seed, 2);
  std::vector<std::vector<double>> xs(count, std::vector<double>(n));
  for (int d = 0; d < n; ++d) {
    std::vector<long> perm(count);
    for (long i = 0; i < count; ++i) perm[i] = i;
    for (long i = count - 1; i > 0; --i)
      std::swap(perm[i], perm[rng.below(static_cast<std::uint32_t>(i + 1))]);
    for (long i = 0; i < count; ++i) xs[i][d] = (perm[i] + rng.uniform()) / count;
  }
  return xs;
}

}  // namespace

int main(int argc, char** argv) {
  int vars = 2, subproblems = 12, sweep_evals = 40, anchor_evals = 60, seeds = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const int value = std::atoi(argv[i + 1]);
    if (key == "--vars") vars = value;
    else if (key == "--subproblems") subproblems = value;
    else if (key == "--sweep-evals") sweep_evals = value;
    else if (key == "--anchor-evals") anchor_evals = value;
    else if (key == "--seeds") seeds = value;
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  for (bool convex : {true, false}) {
    const Problem p = zdt(convex, vars);
    const double exact = 1.21 - (convex ? 1.0 / 3.0 : 2.0 / 3.0);
    const char* name = convex ? "zdt1_like" : "zdt2_like";
    ParetoOptions o;
    o.subproblems = subproblems;
    o.chains = 4;
    o.anchor_search.max_evaluations = anchor_evals;
    o.sweep_search.max_evaluations = sweep_evals;
    o.threads = 1;
    const auto start = std::chrono::steady_clock::now();
    const ParetoResult r = pareto_front(p, {0, 1}, o);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::vector<Point2> archive;
    for (std::size_t i : r.archive)
      archive.push_back({r.history[i].outcome.objectives[0], r.history[i].outcome.objectives[1]});
    const double hv = hypervolume_2d(archive, {1.1, 1.1});
    const long budget = r.evaluations;
    std::printf("problem=%s vars=%d method=epsilon_search evaluations=%ld hypervolume=%.5f ratio=%.4f "
                "front=%zu wall_s=%.3f evals_per_hour=%.3g\n",
                name, vars, budget, hv, hv / exact, archive.size(), wall,
                wall > 0 ? budget / wall * 3600 : 0.0);
    for (const char* method : {"random", "latin_hypercube"}) {
      double sum = 0, lo = 1e9, hi = -1e9;
      for (int s = 0; s < seeds; ++s) {
        const auto xs = std::strcmp(method, "random") == 0 ? random_points(vars, budget, 100 + s)
                                                           : latin_hypercube(vars, budget, 100 + s);
        const double h = sample_hypervolume(p, xs);
        sum += h;
        lo = std::min(lo, h);
        hi = std::max(hi, h);
      }
      std::printf("problem=%s vars=%d method=%s evaluations=%ld hypervolume=%.5f ratio=%.4f "
                  "min=%.5f max=%.5f seeds=%d\n",
                  name, vars, method, budget, sum / seeds, sum / seeds / exact, lo, hi, seeds);
    }
  }
  return 0;
}
