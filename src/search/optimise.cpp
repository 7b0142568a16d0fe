#include "search/optimise.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

namespace fgs::search {

namespace {

struct NameEntry {
  Algorithm algorithm;
  const char* name;
};
constexpr NameEntry kNames[] = {
    {Algorithm::kCobyla, "cobyla"}, {Algorithm::kBobyqa, "bobyqa"},
    {Algorithm::kNelderMead, "neldermead"}, {Algorithm::kDirect, "direct"},
    {Algorithm::kCrs2, "crs2"}, {Algorithm::kIsres, "isres"},
    {Algorithm::kMlsl, "mlsl"}, {Algorithm::kAuglag, "auglag"},
};

bool is_local(Algorithm a) {
  return a == Algorithm::kCobyla || a == Algorithm::kBobyqa || a == Algorithm::kNelderMead;
}

nlopt_algorithm local_code(Algorithm a) {
  switch (a) {
    case Algorithm::kBobyqa: return NLOPT_LN_BOBYQA;
    case Algorithm::kNelderMead: return NLOPT_LN_NELDERMEAD;
    default: return NLOPT_LN_COBYLA;
  }
}

const char* result_text(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stop value reached";
    case NLOPT_FTOL_REACHED: return "objective tolerance reached";
    case NLOPT_XTOL_REACHED: return "variable tolerance reached";
    case NLOPT_MAXEVAL_REACHED: return "evaluation budget reached";
    case NLOPT_MAXTIME_REACHED: return "time budget reached";
    case NLOPT_FAILURE: return "NLopt failure";
    case NLOPT_INVALID_ARGS: return "NLopt rejected its arguments";
    case NLOPT_OUT_OF_MEMORY: return "NLopt out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "limited by round-off";
    case NLOPT_FORCED_STOP: return "stopped";
    default: return "unknown NLopt result";
  }
}

/// Per-run state shared by the NLopt callbacks.
struct Context {
  Context(Evaluator& e, const Scalarisation& s, const SearchOptions& o, int t, KnownPoints& k)
      : evaluator(e), scalar(s), options(o), task(t), known(k) {}
  Evaluator& evaluator;
  const Scalarisation& scalar;
  const SearchOptions& options;
  int task;
  KnownPoints& known;
  long new_points = 0;
  nlopt_opt outer = nullptr;
  std::vector<Record> history;
  std::vector<double> last_x;
  Record last;
  bool has_last = false;
  bool budget_reached = false;
  std::exception_ptr error;
  bool has_best = false;
  Record best;
  double best_value = 0;
  bool has_least = false;
  Record least;
  double least_violation = 0;
  std::vector<double> extra;

  double violation(const Record& r) {
    double v = r.violation(evaluator.problem());
    if (std::isinf(v)) return v;
    if (scalar.extra_constraint_count) {
      extra.assign(scalar.extra_constraint_count, 0.0);
      scalar.extra_constraints(r.outcome, extra);
      for (double g : extra) v += g > 0 ? g : (std::isnan(g) ? 1e300 : 0.0);
    }
    return v;
  }

  void consider(const Record& r) {
    const double tol = options.constraint_tol;
    if (r.feasible(evaluator.problem(), tol) && extra_feasible(scalar, r, tol)) {
      const double value = scalar.objective(r.outcome);
      if (std::isfinite(value) && (!has_best || value < best_value)) {
        has_best = true;
        best = r;
        best_value = value;
      }
    } else if (!has_best) {
      const double v = violation(r);
      if (!has_least || v < least_violation) {
        has_least = true;
        least = r;
        least_violation = v;
      }
    }
  }

  /// The record at x, or null when the run must stop (budget spent, stop requested, error).
  const Record* at(const double* x, unsigned n) {
    if (has_last && std::equal(last_x.begin(), last_x.end(), x)) return &last;
    if (budget_reached || error || evaluator.stop_requested()) {
      if (outer) nlopt_force_stop(outer);
      return nullptr;
    }
    const long cap = static_cast<long>(kRequestCapFactor) * options.max_evaluations;
    if (static_cast<long>(history.size()) >= cap) {
      budget_reached = true;
      if (outer) nlopt_force_stop(outer);
      return nullptr;
    }
    try {
      last = evaluator.evaluate(std::span<const double>(x, n), task);
    } catch (...) {
      error = std::current_exception();
      if (outer) nlopt_force_stop(outer);
      return nullptr;
    }
    last_x.assign(x, x + n);
    has_last = true;
    if (known.insert(last_x).second) ++new_points;
    history.push_back(last);
    consider(last);
    if (new_points >= options.max_evaluations || static_cast<long>(history.size()) >= cap)
      budget_reached = true;
    return &last;
  }
};

double objective_callback(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<Context*>(data);
  const Record* r = ctx->at(x, n);
  if (!r || !r->outcome.ok) return kFailedValue;
  const double value = ctx->scalar.objective(r->outcome);
  return std::isfinite(value) ? value : kFailedValue;
}

void constraint_callback(unsigned m, double* result, unsigned n, const double* x, double* grad,
                         void* data) {
  auto* ctx = static_cast<Context*>(data);
  const Record* r = ctx->at(x, n);
  if (!r || !r->outcome.ok) {
    std::fill(result, result + m, kFailedValue);
    return;
  }
  const std::size_t nc = ctx->evaluator.problem().constraint_count;
  for (std::size_t i = 0; i < nc; ++i) {
    const double g = r->outcome.constraints[i];
    result[i] = std::isnan(g) ? kFailedValue : g;
  }
  if (ctx->scalar.extra_constraint_count)
    ctx->scalar.extra_constraints(r->outcome,
                                  std::span<double>(result + nc, ctx->scalar.extra_constraint_count));
}

void configure(nlopt_opt opt, const SearchOptions& o, const std::vector<double>& step) {
  nlopt_set_xtol_rel(opt, o.xtol_rel);
  nlopt_set_ftol_rel(opt, o.ftol_rel);
  nlopt_set_maxeval(opt, o.max_evaluations);
  nlopt_set_initial_step(opt, step.data());
}

nlopt_opt make_local(Algorithm a, unsigned n, const SearchOptions& o, const std::vector<double>& lb,
                     const std::vector<double>& ub, const std::vector<double>& step) {
  nlopt_opt local = nlopt_create(local_code(a), n);
  configure(local, o, step);
  nlopt_set_lower_bounds(local, lb.data());
  nlopt_set_upper_bounds(local, ub.data());
  return local;
}

/// Build the optimiser tree for the algorithm; the caller destroys the returned object.
nlopt_opt build(const SearchOptions& o, unsigned n, bool constrained, const std::vector<double>& lb,
                const std::vector<double>& ub, const std::vector<double>& step) {
  auto wrap = [&](nlopt_opt inner) {
    nlopt_opt auglag = nlopt_create(NLOPT_AUGLAG, n);
    nlopt_set_local_optimizer(auglag, inner);
    nlopt_destroy(inner);
    return auglag;
  };
  nlopt_opt opt = nullptr;
  switch (o.algorithm) {
    case Algorithm::kCobyla:
      opt = nlopt_create(NLOPT_LN_COBYLA, n);
      break;
    case Algorithm::kBobyqa:
    case Algorithm::kNelderMead:
      opt = constrained ? wrap(make_local(o.algorithm, n, o, lb, ub, step))
                        : nlopt_create(local_code(o.algorithm), n);
      break;
    case Algorithm::kDirect:
      opt = nlopt_create(constrained ? NLOPT_GN_ORIG_DIRECT_L : NLOPT_GN_DIRECT_L, n);
      break;
    case Algorithm::kCrs2: {
      nlopt_opt crs = nlopt_create(NLOPT_GN_CRS2_LM, n);
      if (constrained) {
        configure(crs, o, step);
        nlopt_set_lower_bounds(crs, lb.data());
        nlopt_set_upper_bounds(crs, ub.data());
        opt = wrap(crs);
      } else {
        opt = crs;
      }
      break;
    }
    case Algorithm::kIsres:
      opt = nlopt_create(NLOPT_GN_ISRES, n);
      break;
    case Algorithm::kMlsl: {
      nlopt_opt mlsl = nlopt_create(NLOPT_G_MLSL_LDS, n);
      nlopt_opt local = make_local(o.local, n, o, lb, ub, step);
      nlopt_set_local_optimizer(mlsl, local);
      nlopt_destroy(local);
      if (constrained) {
        configure(mlsl, o, step);
        nlopt_set_lower_bounds(mlsl, lb.data());
        nlopt_set_upper_bounds(mlsl, ub.data());
        opt = wrap(mlsl);
      } else {
        opt = mlsl;
      }
      break;
    }
    case Algorithm::kAuglag:
      opt = wrap(make_local(o.local, n, o, lb, ub, step));
      break;
  }
  configure(opt, o, step);
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  return opt;
}

}  // namespace

std::optional<Algorithm> algorithm_from_name(std::string_view name) {
  for (const auto& e : kNames)
    if (name == e.name) return e.algorithm;
  return std::nullopt;
}

const char* to_string(Algorithm algorithm) {
  for (const auto& e : kNames)
    if (e.algorithm == algorithm) return e.name;
  return "?";
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const auto& e : kNames) names.emplace_back(e.name);
  return names;
}

bool is_global(Algorithm a) {
  return a == Algorithm::kDirect || a == Algorithm::kCrs2 || a == Algorithm::kIsres ||
         a == Algorithm::kMlsl;
}

bool handles_constraints(Algorithm a) {
  return a == Algorithm::kCobyla || a == Algorithm::kIsres || a == Algorithm::kDirect ||
         a == Algorithm::kAuglag;
}

core::Violation SearchOptions::validate() const {
  using core::broken;
  using core::in_range_rule;
  if (max_evaluations < 1 || max_evaluations > 1000000)
    return broken("max_evaluations", max_evaluations, in_range_rule(1, 1000000));
  if (!(xtol_rel >= 0 && xtol_rel <= 1)) return broken("xtol_rel", xtol_rel, in_range_rule(0, 1));
  if (!(ftol_rel >= 0 && ftol_rel <= 1)) return broken("ftol_rel", ftol_rel, in_range_rule(0, 1));
  if (!(constraint_tol >= 0)) return broken("constraint_tol", constraint_tol, "must be >= 0");
  if (!(initial_step > 0 && initial_step <= 1))
    return broken("initial_step", initial_step, in_range_rule(0, 1, true));
  if (restarts < 0 || restarts > 100) return broken("restarts", restarts, in_range_rule(0, 100));
  if (!is_local(local)) return {"local", to_string(local), "must be one of cobyla, bobyqa, neldermead"};
  if (seed > core::kMaxSeed) return broken("seed", static_cast<double>(seed), in_range_rule(0, static_cast<double>(core::kMaxSeed)));
  return {};
}

bool extra_feasible(const Scalarisation& scalar, const Record& record, double tol) {
  if (!scalar.extra_constraint_count) return true;
  if (!record.outcome.ok) return false;
  std::vector<double> g(scalar.extra_constraint_count, 0.0);
  scalar.extra_constraints(record.outcome, g);
  for (double v : g)
    if (!(v <= tol)) return false;
  return true;
}

SearchResult minimise_scalar(Evaluator& evaluator, const Scalarisation& scalar,
                             const SearchOptions& options, std::span<const double> x0, int task,
                             KnownPoints* known) {
  SearchResult result;
  const Problem& problem = evaluator.problem();
  if (const core::Violation v = problem.validate(); !v.ok()) {
    result.message = "invalid problem: " + v.text();
    return result;
  }
  if (const core::Violation v = options.validate(); !v.ok()) {
    result.message = "invalid options: " + v.text();
    return result;
  }
  const unsigned n = static_cast<unsigned>(problem.variables.size());
  std::vector<double> lb(n), ub(n), step(n), x(n);
  for (unsigned i = 0; i < n; ++i) {
    lb[i] = problem.variables[i].lower;
    ub[i] = problem.variables[i].upper;
    step[i] = options.initial_step * (ub[i] - lb[i]);
    const double start = x0.size() == n ? x0[i] : 0.5 * (lb[i] + ub[i]);
    x[i] = std::clamp(std::isfinite(start) ? start : 0.5 * (lb[i] + ub[i]), lb[i], ub[i]);
  }
  const unsigned m =
      static_cast<unsigned>(problem.constraint_count + scalar.extra_constraint_count);

  KnownPoints own_known;
  Context ctx(evaluator, scalar, options, task, known ? *known : own_known);
  const int runs = is_global(options.algorithm) ? 1 : 1 + options.restarts;
  const int cap = kRequestCapFactor * options.max_evaluations;
  nlopt_result code = NLOPT_FAILURE;
  for (int run = 0; run < runs; ++run) {
    const int remaining = cap - static_cast<int>(ctx.history.size());
    if (remaining <= 0 || ctx.budget_reached || evaluator.stop_requested()) break;
    const double before = ctx.has_best ? ctx.best_value : std::numeric_limits<double>::infinity();
    if (run > 0 && (result.returned_point_feasible || !ctx.has_best)) {
      // Restart from the best point so far with a fresh initial step. After a run that ended at an
      // infeasible point (COBYLA can stall there), restart from that point instead: it is usually
      // close to the constrained optimum, and the next run restores feasibility from there.
      x = ctx.has_best ? ctx.best.x : (ctx.has_least ? ctx.least.x : x);
    }
    nlopt_opt opt = build(options, n, m > 0, lb, ub, step);
    nlopt_set_maxeval(opt, remaining);
    ctx.outer = opt;
    nlopt_set_min_objective(opt, objective_callback, &ctx);
    if (m > 0) {
      std::vector<double> tol(m, 0.5 * options.constraint_tol);
      nlopt_add_inequality_mconstraint(opt, m, constraint_callback, &ctx, tol.data());
    }
    nlopt_srand(options.seed + static_cast<std::uint64_t>(run));
    double value = 0;
    code = nlopt_optimize(opt, x.data(), &value);
    nlopt_destroy(opt);
    ctx.outer = nullptr;
    if (ctx.error) std::rethrow_exception(ctx.error);

    // Re-check NLopt's returned point: it may claim success while violating constraints.
    if (!evaluator.stop_requested()) {
      Record returned;
      if (ctx.has_last && ctx.last_x == x) {
        returned = ctx.last;
      } else {
        returned = evaluator.evaluate(x, task);
        if (ctx.known.insert(x).second) ++ctx.new_points;
        ctx.history.push_back(returned);
        ctx.consider(returned);
      }
      result.returned_point_feasible = returned.feasible(problem, options.constraint_tol) &&
                                       extra_feasible(scalar, returned, options.constraint_tol);
    }
    // Stop restarting once a restart no longer improves the best value.
    if (run > 0 && ctx.has_best && result.returned_point_feasible &&
        !(ctx.best_value < before - options.ftol_rel * std::max(1.0, std::abs(before))))
      break;
  }
  result.nlopt_code = static_cast<int>(code);
  result.evaluations = static_cast<long>(ctx.history.size());
  result.new_points = ctx.new_points;
  result.history = std::move(ctx.history);
  if (ctx.has_best) {
    result.best = std::move(ctx.best);
    result.best_value = ctx.best_value;
    const bool budget = ctx.budget_reached || code == NLOPT_MAXEVAL_REACHED;
    const bool converged = code > 0 && code != NLOPT_MAXEVAL_REACHED && code != NLOPT_MAXTIME_REACHED;
    result.status = converged && !budget ? core::SolveStatus::kConverged
                                         : core::SolveStatus::kNotConverged;
    result.message = budget ? "evaluation budget reached" : result_text(code);
  } else {
    result.status = core::SolveStatus::kInfeasible;
    if (ctx.has_least) result.best = std::move(ctx.least);
    result.best_value = std::numeric_limits<double>::infinity();
    result.message = std::string("no feasible point found (") +
                     (ctx.budget_reached ? "evaluation budget reached" : result_text(code)) + ")";
  }
  if (evaluator.stop_requested()) result.message = "stopped on request";
  return result;
}

SearchResult minimise(const Problem& problem, std::size_t objective, const SearchOptions& options,
                      EvaluationCache* cache, std::span<const double> x0) {
  if (objective >= problem.objective_count) {
    SearchResult result;
    result.message = "objective index out of range";
    return result;
  }
  Evaluator evaluator(problem, cache);
  Scalarisation scalar;
  scalar.objective = [objective](const Outcome& o) { return o.objectives[objective]; };
  return minimise_scalar(evaluator, scalar, options, x0, 0);
}

}  // namespace fgs::search
