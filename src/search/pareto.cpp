#include "search/pareto.hpp"

#include <omp.h>

#include "core/rng.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <set>
#include <numeric>
#include <tuple>

namespace fgs::search {

std::vector<std::size_t> non_dominated(const std::vector<Point2>& points) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (std::isfinite(points[i][0]) && std::isfinite(points[i][1])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (points[a][0] != points[b][0]) return points[a][0] < points[b][0];
    return points[a][1] < points[b][1];
  });
  std::vector<std::size_t> front;
  double best_second = std::numeric_limits<double>::infinity();
  for (std::size_t i : order) {
    if (points[i][1] < best_second) {
      front.push_back(i);
      best_second = points[i][1];
    }
  }
  return front;
}

double hypervolume_2d(const std::vector<Point2>& points, Point2 reference) {
  std::vector<Point2> inside;
  for (const auto& p : points)
    if (p[0] < reference[0] && p[1] < reference[1]) inside.push_back(p);
  const auto front = non_dominated(inside);
  double area = 0;
  for (std::size_t k = 0; k < front.size(); ++k) {
    const Point2& p = inside[front[k]];
    const double next = k + 1 < front.size() ? inside[front[k + 1]][0] : reference[0];
    area += (next - p[0]) * (reference[1] - p[1]);
  }
  return area;
}

double Normalisation::normalise(std::size_t i, double f) const {
  return (f - ideal[i]) / (nadir[i] - ideal[i]);
}
double Normalisation::denormalise(std::size_t i, double u) const {
  return ideal[i] + u * (nadir[i] - ideal[i]);
}

std::optional<Scalarisation2> scalarisation_from_name(std::string_view name) {
  if (name == "epsilon") return Scalarisation2::kEpsilonConstraint;
  if (name == "tchebycheff") return Scalarisation2::kTchebycheff;
  if (name == "weighted_sum") return Scalarisation2::kWeightedSum;
  return std::nullopt;
}

const char* to_string(Scalarisation2 method) {
  switch (method) {
    case Scalarisation2::kEpsilonConstraint: return "epsilon";
    case Scalarisation2::kTchebycheff: return "tchebycheff";
    case Scalarisation2::kWeightedSum: return "weighted_sum";
  }
  return "?";
}

core::Violation ParetoOptions::validate() const {
  using core::broken;
  using core::in_range_rule;
  if (subproblems < 1 || subproblems > 1000)
    return broken("subproblems", subproblems, in_range_rule(1, 1000));
  if (chains < 1 || chains > 1000) return broken("chains", chains, in_range_rule(1, 1000));
  // rho weighs the other objective against the scalarised one; above 0.5 it dominates it.
  if (!(augmentation >= 0 && augmentation <= 0.5))
    return broken("augmentation", augmentation, in_range_rule(0, 0.5));
  if (!(anchor_tolerance >= 0 && anchor_tolerance <= 1))
    return broken("anchor_tolerance", anchor_tolerance, in_range_rule(0, 1));
  if (auto v = reference_violation(reference); !v.ok()) return v;
  if (threads < 0) return broken("threads", threads, "must be >= 0");
  if (initial_samples < -1 || initial_samples > 10000)
    return broken("initial_samples", initial_samples, in_range_rule(-1, 10000) + " (-1: automatic)");
  if (seed > core::kMaxSeed) return broken("seed", static_cast<double>(seed), in_range_rule(0, static_cast<double>(core::kMaxSeed)));
  if (auto v = anchor_search.validate(); !v.ok()) return v.nested("anchor_search");
  if (auto v = sweep_search.validate(); !v.ok()) return v.nested("sweep_search");
  return {};
}

core::Violation reference_violation(Point2 reference) {
  for (int i = 0; i < 2; ++i)
    if (!(reference[i] > 1 && reference[i] <= 100))
      return core::broken("reference[" + std::to_string(i) + "]", reference[i], core::in_range_rule(1, 100, true));
  return {};
}

int initial_sample_count(const ParetoOptions& options, std::size_t variables) {
  return options.initial_samples >= 0 ? options.initial_samples
                                      : 2 * static_cast<int>(variables) + 1;
}

std::vector<std::vector<double>> latin_hypercube(const Problem& problem, int count,
                                                 std::uint64_t seed) {
  const std::size_t n = problem.variables.size();
  if (count <= 0) return {};
  std::vector<std::vector<double>> xs(count, std::vector<double>(n));
  core::Rng rng(seed, 0x4c48u);  // a stream of its own: independent of the optimisers' draws
  std::vector<int> perm(count);
  for (std::size_t d = 0; d < n; ++d) {
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = count - 1; i > 0; --i)
      std::swap(perm[i], perm[rng.below(static_cast<std::uint32_t>(i + 1))]);
    const Variable& v = problem.variables[d];
    for (int i = 0; i < count; ++i) {
      const double u = std::min((perm[i] + rng.uniform()) / count, std::nextafter(1.0, 0.0));
      xs[i][d] = std::clamp(v.lower + u * (v.upper - v.lower), v.lower, v.upper);
    }
  }
  return xs;
}

std::vector<std::size_t> archive_of(const Problem& problem, const std::vector<Record>& records,
                                    std::array<std::size_t, 2> objectives, double tol) {
  std::vector<Point2> points(records.size(), Point2{NAN, NAN});
  for (std::size_t i = 0; i < records.size(); ++i)
    if (records[i].feasible(problem, tol))
      points[i] = {records[i].outcome.objectives[objectives[0]],
                   records[i].outcome.objectives[objectives[1]]};
  return non_dominated(points);
}

double normalised_hypervolume(const std::vector<Record>& records,
                              const std::vector<std::size_t>& members,
                              std::array<std::size_t, 2> objectives, const Normalisation& norm,
                              Point2 reference) {
  std::vector<Point2> points;
  for (std::size_t i : members)
    points.push_back(norm.normalise(Point2{records[i].outcome.objectives[objectives[0]],
                                           records[i].outcome.objectives[objectives[1]]}));
  return hypervolume_2d(points, reference);
}

namespace {

constexpr int kInitialTask = -3;  ///< task tag of the initial design's records

/// Live front for progress lines (raw objective values; small, so a linear update suffices).
class LiveFront {
 public:
  void add(Point2 p) {
    for (const auto& q : front_)
      if (q[0] <= p[0] && q[1] <= p[1]) return;
    std::erase_if(front_, [&](const Point2& q) { return p[0] <= q[0] && p[1] <= q[1]; });
    front_.push_back(p);
  }
  const std::vector<Point2>& points() const { return front_; }

 private:
  std::vector<Point2> front_;
};

/// `norm` widened to the extremes of `front` (raw points, any order) when the front holds a point
/// beyond an ideal value (an anchor that stopped on its budget, or a noisy objective).
Normalisation widened(Normalisation norm, const std::vector<Point2>& front) {
  if (front.empty()) return norm;
  Point2 lo = front[0], hi = front[0];  // per objective over the front
  for (const auto& p : front)
    for (int i = 0; i < 2; ++i) {
      lo[i] = std::min(lo[i], p[i]);
      hi[i] = std::max(hi[i], p[i]);
    }
  if (lo[0] < norm.ideal[0] || lo[1] < norm.ideal[1]) {
    norm.ideal = {std::min(norm.ideal[0], lo[0]), std::min(norm.ideal[1], lo[1])};
    norm.nadir = {std::max(norm.nadir[0], hi[0]), std::max(norm.nadir[1], hi[1])};
  }
  return norm;
}

Scalarisation make_scalar(Scalarisation2 method, double parameter, double rho,
                          const Normalisation& norm, std::array<std::size_t, 2> obj) {
  Scalarisation s;
  auto u = [norm, obj](const Outcome& o, std::size_t i) {
    return norm.normalise(i, o.objectives[obj[i]]);
  };
  switch (method) {
    case Scalarisation2::kEpsilonConstraint:
      s.objective = [u, rho](const Outcome& o) { return u(o, 0) + rho * u(o, 1); };
      s.extra_constraint_count = 1;
      s.extra_constraints = [u, parameter](const Outcome& o, std::span<double> g) {
        g[0] = u(o, 1) - parameter;
      };
      break;
    case Scalarisation2::kTchebycheff:
      s.objective = [u, rho, parameter](const Outcome& o) {
        const double a = u(o, 0), b = u(o, 1);
        return std::max(parameter * a, (1 - parameter) * b) + rho * (a + b);
      };
      break;
    case Scalarisation2::kWeightedSum:
      s.objective = [u, parameter](const Outcome& o) {
        return parameter * u(o, 0) + (1 - parameter) * u(o, 1);
      };
      break;
  }
  return s;
}

/// Lexicographic anchor: minimise objective a, then objective b with a held near its optimum.
/// `x0`: start point (empty: the box centre); `known`: the initial design's points (no budget).
SearchResult run_anchor(Evaluator& ev, std::array<std::size_t, 2> obj, int which,
                        const ParetoOptions& o, int task, std::vector<double> x0,
                        KnownPoints known) {
  const std::size_t a = obj[which], b = obj[1 - which];
  Scalarisation first;
  first.objective = [a](const Outcome& out) { return out.objectives[a]; };
  // Stage 2 starts at stage 1's optimum: its first simplex is mostly known.
  SearchResult stage1 = minimise_scalar(ev, first, o.anchor_search, x0, task, &known);
  if (stage1.status == core::SolveStatus::kInfeasible || ev.stop_requested()) return stage1;
  double lo = stage1.best_value, hi = stage1.best_value;
  for (const auto& r : stage1.history)
    if (r.feasible(ev.problem(), o.anchor_search.constraint_tol)) {
      lo = std::min(lo, r.outcome.objectives[a]);
      hi = std::max(hi, r.outcome.objectives[a]);
    }
  const double bound = stage1.best_value + o.anchor_tolerance * (hi - lo);
  Scalarisation second;
  second.objective = [b](const Outcome& out) { return out.objectives[b]; };
  second.extra_constraint_count = 1;
  second.extra_constraints = [a, bound](const Outcome& out, std::span<double> g) {
    g[0] = out.objectives[a] - bound;
  };
  SearchResult stage2 = minimise_scalar(ev, second, o.anchor_search, stage1.best.x, task, &known);
  SearchResult anchor = stage2.status == core::SolveStatus::kInfeasible ? stage1 : stage2;
  anchor.history = std::move(stage1.history);
  anchor.history.insert(anchor.history.end(), stage2.history.begin(), stage2.history.end());
  anchor.evaluations = stage1.evaluations + stage2.evaluations;
  anchor.best_value = stage1.best_value;  // the optimum of objective a (the ideal value)
  return anchor;
}

/// Best record of `records` for objective a (ties: objective b), feasible ones first, else the least
/// violating one; empty when there are no records.
std::vector<double> best_start(const Problem& problem, const std::vector<Record>& records,
                               std::size_t a, std::size_t b, double tol) {
  const Record* best = nullptr;
  auto key = [&](const Record& r) {
    const bool feasible = r.feasible(problem, tol);
    return std::make_tuple(feasible ? 0 : 1, feasible ? 0.0 : r.violation(problem),
                           feasible ? r.outcome.objectives[a] : 0.0,
                           feasible ? r.outcome.objectives[b] : 0.0);
  };
  for (const auto& r : records)
    if (r.outcome.ok && (!best || key(r) < key(*best))) best = &r;
  return best ? best->x : std::vector<double>{};
}

}  // namespace

ParetoResult pareto_front(const Problem& problem, std::array<std::size_t, 2> obj,
                          const ParetoOptions& options, EvaluationCache* cache,
                          const ParetoProgressFn& progress) {
  ParetoResult result;
  result.reference = options.reference;
  if (const core::Violation v = problem.validate(); !v.ok()) {
    result.message = "invalid problem: " + v.text();
    return result;
  }
  if (const core::Violation v = options.validate(); !v.ok()) {
    result.message = "invalid options: " + v.text();
    return result;
  }
  if (obj[0] >= problem.objective_count || obj[1] >= problem.objective_count || obj[0] == obj[1]) {
    result.message = "two distinct objective indices below the objective count";
    return result;
  }
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const double tol = options.sweep_search.constraint_tol;

  // Progress: a live front of every feasible evaluation.
  std::mutex live_mutex;
  LiveFront live;
  ParetoProgress state;
  state.subproblems_total = options.subproblems;
  state.best_f = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Normalisation live_norm;
  Evaluator evaluator(problem, cache);
  if (progress) {
    evaluator.set_observer([&](const Record& r) {
      std::lock_guard lock(live_mutex);
      if (r.feasible(problem, tol)) {
        const Point2 p{r.outcome.objectives[obj[0]], r.outcome.objectives[obj[1]]};
        state.best_f = {std::min(state.best_f[0], p[0]), std::min(state.best_f[1], p[1])};
        live.add(p);
      }
      state.evaluations = evaluator.evaluations();
      state.cache_hits = evaluator.cache_hits();
      state.front_size = live.points().size();
      if (state.normalised) {
        // Same rule as the final figure: widened to the front's extremes where it beats an anchor.
        const Normalisation n = widened(live_norm, live.points());
        std::vector<Point2> u;
        for (const auto& p : live.points()) u.push_back(n.normalise(p));
        state.hypervolume = hypervolume_2d(u, options.reference);
      }
      progress(state);
    });
  }

  std::exception_ptr error;
  std::mutex error_mutex;
  auto guard = [&](auto&& body) {
    try {
      body();
    } catch (...) {
      std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
      evaluator.request_stop();
    }
  };

  // 0. The initial design: a Latin hypercube evaluated in parallel, kept in sample order.
  const auto samples =
      latin_hypercube(problem, initial_sample_count(options, problem.variables.size()), options.seed);
  {
    std::vector<Record> records(samples.size());
    std::vector<char> done(samples.size(), 0);
    const int n_samples = static_cast<int>(samples.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int i = 0; i < n_samples; ++i)
      guard([&] {
        if (evaluator.stop_requested()) return;
        records[i] = evaluator.evaluate(samples[i], kInitialTask);
        done[i] = 1;
      });
    if (error) std::rethrow_exception(error);
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (done[i]) result.history.push_back(std::move(records[i]));
    result.initial_samples = result.history.size();
  }
  KnownPoints sample_points;
  for (const auto& r : result.history) sample_points.insert(r.x);

  // 1. Anchors, both at once, each from the best sample for its objective.
  const std::vector<Record> initial = result.history;
#pragma omp parallel for schedule(static, 1) num_threads(std::min(threads, 2))
  for (int which = 0; which < 2; ++which)
    guard([&] {
      result.anchors[which] =
          run_anchor(evaluator, obj, which, options, -1 - which,
                     best_start(problem, initial, obj[which], obj[1 - which], tol), sample_points);
    });
  if (error) std::rethrow_exception(error);

  for (int which = 0; which < 2; ++which)
    result.history.insert(result.history.end(), result.anchors[which].history.begin(),
                          result.anchors[which].history.end());
  const bool anchors_ok = result.anchors[0].status != core::SolveStatus::kInfeasible &&
                          result.anchors[1].status != core::SolveStatus::kInfeasible;
  if (anchors_ok) {
    Normalisation& n = result.normalisation;
    const auto& a1 = result.anchors[0].best.outcome.objectives;
    const auto& a2 = result.anchors[1].best.outcome.objectives;
    n.ideal = {std::min(a1[obj[0]], result.anchors[0].best_value),
               std::min(a2[obj[1]], result.anchors[1].best_value)};
    n.nadir = {a2[obj[0]], a1[obj[1]]};
    for (int i = 0; i < 2; ++i) {
      const double scale = std::max(1.0, std::abs(n.ideal[i]));
      if (!(n.nadir[i] - n.ideal[i] > 1e-12 * scale)) n.nadir[i] = n.ideal[i] + scale;
    }
    {
      std::lock_guard lock(live_mutex);
      live_norm = n;
      state.normalised = true;
    }

    // 2. The sweep: `chains` contiguous runs of sub-problems, each warm-started along its run.
    const int K = options.subproblems;
    const int C = std::min(options.chains, K);
    result.sweep.resize(K);
    const std::vector<Record> anchor_history = result.history;  // initial design and anchors
    // Start of each chain, chosen in chain order so the chains start from different points: the
    // best known evaluation for the chain's first sub-problem (those meeting its own constraint
    // first, then the scalar value, then the distance of normalised f2 to its eps level) not yet
    // taken by an earlier chain; anchor 2 when none is feasible.
    std::vector<std::vector<double>> chain_start(C);
    {
      std::set<std::vector<double>> taken;
      for (int c = 0; c < C; ++c) {
        const int k = c * K / C;
        const double parameter = 1.0 - (k + 1.0) / (K + 1.0);
        const Scalarisation s = make_scalar(options.method, parameter, options.augmentation, n, obj);
        chain_start[c] = result.anchors[1].best.x;
        std::tuple<int, double, double> best{2, 0.0, 0.0};
        bool found = false;
        for (const auto& r : anchor_history) {
          if (!r.feasible(problem, tol) || taken.count(r.x)) continue;
          const auto key = std::make_tuple(
              extra_feasible(s, r, tol) ? 0 : 1, s.objective(r.outcome),
              std::abs(n.normalise(1, r.outcome.objectives[obj[1]]) - parameter));
          if (!found || key < best) {
            best = key;
            chain_start[c] = r.x;
            found = true;
          }
        }
        taken.insert(chain_start[c]);
      }
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int c = 0; c < C; ++c) {
      guard([&] {
        const int begin = c * K / C, end = (c + 1) * K / C;
        // Points this chain knows: the anchors' and its own earlier sub-problems' (a warm start at
        // the previous optimum re-asks for many of them; that costs no budget).
        KnownPoints known;
        for (const auto& r : anchor_history) known.insert(r.x);
        std::vector<double> x0;
        for (int k = begin; k < end && !evaluator.stop_requested(); ++k) {
          const double parameter = 1.0 - (k + 1.0) / (K + 1.0);
          const Scalarisation s =
              make_scalar(options.method, parameter, options.augmentation, n, obj);
          if (k == begin) x0 = chain_start[c];
          SubproblemResult& sub = result.sweep[k];
          sub.index = k;
          sub.parameter = parameter;
          sub.chain = c;
          sub.search = minimise_scalar(evaluator, s, options.sweep_search, x0, k, &known);
          if (!sub.search.best.x.empty()) x0 = sub.search.best.x;
          std::lock_guard lock(live_mutex);
          ++state.subproblems_done;
        }
      });
    }
    if (error) std::rethrow_exception(error);
    for (const auto& sub : result.sweep)
      result.history.insert(result.history.end(), sub.search.history.begin(),
                            sub.search.history.end());
  }

  // 3. Archive of every evaluation and hypervolumes.
  result.archive = archive_of(problem, result.history, obj, tol);
  result.evaluations = evaluator.evaluations();
  result.cache_hits = evaluator.cache_hits();
  if (!anchors_ok) {
    result.status = core::SolveStatus::kInfeasible;
    result.message = "an anchor found no feasible point: " +
                     (result.anchors[0].status == core::SolveStatus::kInfeasible
                          ? result.anchors[0].message
                          : result.anchors[1].message);
    return result;
  }
  // The sweep ran on the anchors' normalisation. When the archive holds points beyond an anchor
  // (an anchor stopped on its budget, or a noisy objective), the reported normalisation is widened
  // to the archive's extremes, so normalised values of the front lie in [0, 1].
  if (!result.archive.empty()) {
    std::vector<Point2> front;
    for (std::size_t i : result.archive)
      front.push_back({result.history[i].outcome.objectives[obj[0]],
                       result.history[i].outcome.objectives[obj[1]]});
    const Normalisation n = widened(result.normalisation, front);
    result.anchors_widened = n.ideal != result.normalisation.ideal;
    result.normalisation = n;
  }
  result.hypervolume = normalised_hypervolume(result.history, result.archive, obj,
                                              result.normalisation, options.reference);
  std::vector<Point2> sweep_points;
  for (const auto& anchor : result.anchors)
    sweep_points.push_back(result.normalisation.normalise(Point2{
        anchor.best.outcome.objectives[obj[0]], anchor.best.outcome.objectives[obj[1]]}));
  bool all_converged = true;
  for (const auto& sub : result.sweep) {
    if (sub.search.status == core::SolveStatus::kInfeasible) {
      all_converged = false;
      continue;
    }
    if (sub.search.status != core::SolveStatus::kConverged) all_converged = false;
    sweep_points.push_back(result.normalisation.normalise(
        Point2{sub.search.best.outcome.objectives[obj[0]], sub.search.best.outcome.objectives[obj[1]]}));
  }
  result.hypervolume_sweep = hypervolume_2d(sweep_points, options.reference);
  result.status = all_converged ? core::SolveStatus::kConverged : core::SolveStatus::kNotConverged;
  result.message = all_converged ? "every sub-problem converged"
                                 : "some sub-problems stopped on their budget or found no feasible point";
  return result;
}

}  // namespace fgs::search
