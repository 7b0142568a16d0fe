// bench_bayes: hypervolume over the exact value at small budgets for the Bayesian-optimisation front
// search (EHVI, sequential and q = 2; ParEGO on request), the epsilon-constraint search, Latin-
// hypercube and uniform random sampling, and NSGA-II from pagmo when it was found at configure time.
//
//   build/bench/search/bench_bayes                          every problem, method, budget; 5 seeds
//   build/bench/search/bench_bayes --problems zdt1_2,branin_currin --methods bayes_q1,lhs --seeds 2
//
// Problems: zdt1_2 zdt2_2 zdt3_2 zdt1_6 zdt2_6 zdt3_6 dtlz2_4 branin_currin (analytic_problems.hpp).
// Methods: bayes_q1 bayes_q2 parego_q1 epsilon lhs random nsga2; bayes_q1_init2n2 and bayes_q2_init2n2 use
// an initial design of 2 (n + 1) points (the default before 2026-12-22) instead of the default n + 1.
// One normalisation per problem (ideal and nadir of its true front), reference (1.1, 1.1); the ratio
// is the hypervolume of all evaluated points over that of the true front. Methods whose run does not
// depend on the budget (Bayesian optimisation with a fixed initial design, NSGA-II) run once at the
// largest budget and are read off at the smaller ones: their first B evaluations are exactly what a
// run of budget B evaluates. The others run once per budget.
// Prints one line per run (key=value) and a Markdown table of mean and minimum over seeds.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "analytic_problems.hpp"
#include "core/rng.hpp"
#include "search/bayes.hpp"
#include "search/pareto.hpp"

#ifdef FGS_HAVE_PAGMO
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#endif

using namespace fgs;
using namespace fgs::search;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

bench::AnalyticProblem make_problem(const std::string& name) {
  if (name == "zdt1_2") return bench::zdt(1, 2);
  if (name == "zdt2_2") return bench::zdt(2, 2);
  if (name == "zdt3_2") return bench::zdt(3, 2);
  if (name == "zdt1_6") return bench::zdt(1, 6);
  if (name == "zdt2_6") return bench::zdt(2, 6);
  if (name == "zdt3_6") return bench::zdt(3, 6);
  if (name == "dtlz2_4") return bench::dtlz2(4);
  if (name == "branin_currin") return bench::branin_currin();
  std::fprintf(stderr, "unknown problem %s\n", name.c_str());
  std::exit(2);
}

/// Objective values of evaluations in evaluation order (the caller's budget prefix is taken later).
using Trace = std::vector<Point2>;

Trace trace_of(const std::vector<Record>& history) {
  Trace t;
  for (const auto& r : history)
    if (r.outcome.ok && r.outcome.objectives.size() >= 2)
      t.push_back({r.outcome.objectives[0], r.outcome.objectives[1]});
  return t;
}

double ratio(const bench::AnalyticProblem& p, const Trace& t, std::size_t budget) {
  std::vector<Point2> u;
  for (std::size_t i = 0; i < std::min(budget, t.size()); ++i) u.push_back(p.norm.normalise(t[i]));
  return hypervolume_2d(u, {1.1, 1.1}) / p.exact_hypervolume;
}

Trace sample(const Problem& p, const std::vector<std::vector<double>>& xs) {
  Trace t;
  for (const auto& x : xs) {
    const Outcome o = p.evaluate(x);
    t.push_back({o.objectives[0], o.objectives[1]});
  }
  return t;
}

std::vector<std::vector<double>> random_points(std::size_t n, int count, std::uint64_t seed) {
  core::Rng rng(seed, 1);
  std::vector<std::vector<double>> xs(count, std::vector<double>(n));
  for (auto& x : xs)
    for (auto& v : x) v = rng.uniform();
  return xs;
}

/// The epsilon-constraint search sized to a budget B: an initial design of min(2n + 1, B / 2)
/// points, four anchor stages of a = max(1, R / 8) new points each (R = B - design), then 4
/// sub-problems sharing the rest. Known points cost no budget, so the run may use fewer than B;
/// a run that asks for more is cut to its first B evaluations.
Trace epsilon_run(const Problem& p, int budget, std::uint64_t seed, long& used) {
  const int n = static_cast<int>(p.variables.size());
  ParetoOptions o;
  o.initial_samples = std::min(2 * n + 1, budget / 2);
  const int rest = budget - o.initial_samples;
  const int a = std::max(1, rest / 8);
  o.subproblems = 4;
  o.chains = 2;
  o.anchor_search.max_evaluations = a;
  o.sweep_search.max_evaluations = std::max(1, (rest - 4 * a) / o.subproblems);
  o.threads = 1;
  o.seed = seed;
  const ParetoResult r = pareto_front(p, {0, 1}, o);
  // Distinct points in history order (a re-asked point is a cache hit, not a new evaluation).
  std::vector<std::vector<double>> seen;
  Trace t;
  for (const auto& rec : r.history) {
    if (std::find(seen.begin(), seen.end(), rec.x) != seen.end()) continue;
    seen.push_back(rec.x);
    if (rec.outcome.ok) t.push_back({rec.outcome.objectives[0], rec.outcome.objectives[1]});
  }
  used = static_cast<long>(std::min<std::size_t>(t.size(), budget));
  t.resize(used);
  return t;
}

#ifdef FGS_HAVE_PAGMO
/// pagmo user problem that records every evaluation in order.
struct RecordingProblem {
  const Problem* p = nullptr;
  std::shared_ptr<Trace> trace;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    const Outcome o = p->evaluate(x);
    trace->push_back({o.objectives[0], o.objectives[1]});
    return {o.objectives[0], o.objectives[1]};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    pagmo::vector_double lb, ub;
    for (const auto& v : p->variables) {
      lb.push_back(v.lower);
      ub.push_back(v.upper);
    }
    return {lb, ub};
  }
  pagmo::vector_double::size_type get_nobj() const { return 2; }
};

constexpr unsigned kNsgaPopulation = 12;  ///< smallest multiple of 4 above the 2-variable designs

Trace nsga2_run(const Problem& p, int budget, unsigned seed) {
  RecordingProblem udp{&p, std::make_shared<Trace>()};
  pagmo::problem prob{udp};
  pagmo::population pop{prob, kNsgaPopulation, seed};
  const unsigned generations = (budget + kNsgaPopulation - 1) / kNsgaPopulation;
  pagmo::algorithm algo{pagmo::nsga2(generations, 0.95, 10., 1.0 / p.variables.size(), 20., seed)};
  pop = algo.evolve(pop);
  return *pop.get_problem().extract<RecordingProblem>()->trace;
}
#endif

struct Cell {
  std::vector<double> ratios;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> problems{"zdt1_2", "zdt2_2", "zdt3_2", "zdt1_6", "zdt2_6", "zdt3_6",
                                    "dtlz2_4", "branin_currin"};
  std::vector<std::string> methods{"bayes_q1", "bayes_q2", "epsilon", "lhs", "random", "nsga2"};
  std::vector<int> budgets{20, 50, 100};
  int seeds = 5, threads = 1;
  for (int i = 1; i < argc; i += 2) {
    if (i + 1 == argc) {
      std::fprintf(stderr, "option %s needs a value\n", argv[i]);
      return 2;
    }
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--problems") problems = split(value);
    else if (key == "--methods") methods = split(value);
    else if (key == "--budgets") {
      budgets.clear();
      for (const auto& b : split(value)) budgets.push_back(std::atoi(b.c_str()));
    } else if (key == "--seeds") seeds = std::atoi(value.c_str());
    else if (key == "--threads") threads = std::atoi(value.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return 2;
    }
  }
  std::sort(budgets.begin(), budgets.end());
  const int largest = budgets.back();
#ifndef FGS_HAVE_PAGMO
  std::erase(methods, std::string("nsga2"));
  std::printf("# pagmo not found at configure time: NSGA-II skipped\n");
#endif

  std::map<std::pair<std::string, int>, std::map<std::string, Cell>> table;
  for (const auto& name : problems) {
    const bench::AnalyticProblem ap = make_problem(name);
    std::printf("# problem=%s variables=%zu exact_hypervolume=%.6f ideal=(%.6g,%.6g) nadir=(%.6g,%.6g)\n",
                name.c_str(), ap.problem.variables.size(), ap.exact_hypervolume, ap.norm.ideal[0],
                ap.norm.ideal[1], ap.norm.nadir[0], ap.norm.nadir[1]);
    std::fflush(stdout);
    for (const auto& method : methods) {
      for (int s = 0; s < seeds; ++s) {
        const std::uint64_t seed = 1 + s;
        const auto start = std::chrono::steady_clock::now();
        std::map<int, Trace> traces;  // per budget (one entry at `largest` for read-off methods)
        std::map<int, long> used;
        if (method == "bayes_q1" || method == "bayes_q2" || method == "parego_q1" ||
            method == "bayes_q1_init2n2" || method == "bayes_q2_init2n2") {
          BayesOptions o;
          o.max_evaluations = largest;
          o.batch_size = method.starts_with("bayes_q2") ? 2 : 1;
          if (method.ends_with("_init2n2")) o.initial_samples = 2 * (static_cast<int>(ap.problem.variables.size()) + 1);
          o.acquisition = method == "parego_q1" ? Acquisition::kParego : Acquisition::kEhvi;
          o.threads = threads;
          o.seed = seed;
          traces[largest] = trace_of(bayes_front(ap.problem, {0, 1}, o).history);
        } else if (method == "nsga2") {
#ifdef FGS_HAVE_PAGMO
          traces[largest] = nsga2_run(ap.problem, largest, static_cast<unsigned>(seed));
#endif
        } else {
          for (int b : budgets) {
            if (method == "epsilon") {
              traces[b] = epsilon_run(ap.problem, b, seed, used[b]);
            } else if (method == "lhs") {
              traces[b] = sample(ap.problem, latin_hypercube(ap.problem, b, 100 + seed));
            } else if (method == "random") {
              traces[b] = sample(ap.problem, random_points(ap.problem.variables.size(), b, 100 + seed));
            } else {
              std::fprintf(stderr, "unknown method %s\n", method.c_str());
              return 2;
            }
          }
        }
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        for (int b : budgets) {
          const Trace& t = traces.count(b) ? traces[b] : traces[largest];
          const long evaluations = used.count(b) ? used[b] : static_cast<long>(std::min<std::size_t>(b, t.size()));
          const double r = ratio(ap, t, b);
          table[{name, b}][method].ratios.push_back(r);
          std::printf("problem=%s method=%s seed=%llu budget=%d evaluations=%ld ratio=%.4f wall_s=%.2f\n",
                      name.c_str(), method.c_str(), static_cast<unsigned long long>(seed), b,
                      evaluations, r, wall);
        }
        std::fflush(stdout);
      }
    }
  }

  std::printf("\n| problem | budget |");
  for (const auto& m : methods) std::printf(" %s |", m.c_str());
  std::printf("\n|---|---|");
  for (std::size_t i = 0; i < methods.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& name : problems)
    for (int b : budgets) {
      std::printf("| %s | %d |", name.c_str(), b);
      for (const auto& m : methods) {
        const auto& r = table[{name, b}][m].ratios;
        if (r.empty()) {
          std::printf(" - |");
          continue;
        }
        double sum = 0, lo = 1e9;
        for (double v : r) {
          sum += v;
          lo = std::min(lo, v);
        }
        std::printf(" %.3f (%.3f) |", sum / r.size(), lo);
      }
      std::printf("\n");
    }
  std::printf("\nCells: mean (minimum) over %d seeds of hypervolume / exact value.\n", seeds);
  return 0;
}
