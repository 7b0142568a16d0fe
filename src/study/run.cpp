#include "study/run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "search/evaluator.hpp"

namespace fgs::study {

FrontPlacement place_against_front(const std::vector<search::Point2>& front, search::Point2 r) {
  FrontPlacement out;
  out.gap = std::numeric_limits<double>::infinity();
  out.nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < front.size(); ++k) {
    const auto& p = front[k];
    if (p[0] <= r[0] && p[1] <= r[1] && (p[0] < r[0] || p[1] < r[1])) out.dominated = true;
    out.gap = std::min(out.gap, std::max(p[0] - r[0], p[1] - r[1]));
    const double d = std::hypot(p[0] - r[0], p[1] - r[1]);
    if (d < out.nearest) {
      out.nearest = d;
      out.nearest_member = k;
    }
  }
  return out;
}

namespace {

std::string format_value(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

/// A search record in study units, with its candidate's closure.
Point to_point(const search::Record& r, const search::Problem& problem, double tol,
               const ResolvedObjectives& resolved, CandidateMemo& memo) {
  Point p;
  p.x = r.x;
  p.task = r.task;
  p.ok = r.outcome.ok;
  p.feasible = r.feasible(problem, tol);
  p.cached = r.cached;
  p.time_s = r.outcome.time_s;
  p.reason = r.outcome.reason;
  if (r.outcome.ok) {
    for (std::size_t i = 0; i < resolved.objectives.size() && i < r.outcome.objectives.size(); ++i)
      p.objectives.push_back(resolved.raw(i, r.outcome.objectives[i]));
    p.constraints = r.outcome.constraints;
  }
  const Candidate c = memo.get(r.x);
  p.solved = c.ok();
  p.closure_value = c.ok() ? closure_value(*c.solved()) : std::nan("");
  p.model_porosity = c.ok() ? c.closure->model_porosity : std::nan("");
  if (c.ok()) p.design = *c.solved();
  return p;
}

/// Normalisation of a front by its own extremes (members sorted along the first objective).
search::Normalisation own_extremes(const std::vector<search::Record>& records,
                                   const std::vector<std::size_t>& front) {
  search::Normalisation n;
  if (front.empty()) return n;
  const auto& lo = records[front.front()].outcome.objectives;
  const auto& hi = records[front.back()].outcome.objectives;
  n.ideal = {lo[0], hi[1]};
  n.nadir = {hi[0], lo[1]};
  for (int i = 0; i < 2; ++i)
    if (!(n.nadir[i] > n.ideal[i])) n.nadir[i] = n.ideal[i] + 1;
  return n;
}

}  // namespace

namespace {
EvaluationRequest request_for(int level, std::span<const double> x, int reference,
                              const porosity::ClosureResult& closure) {
  EvaluationRequest r{level, std::vector<double>(x.begin(), x.end()), reference};
  r.closure_value = closure.value;
  r.closure_model_offset = closure.design.closure.model_offset;
  return r;
}
}  // namespace

search::Outcome serve_request(const Study& study, const ResolvedObjectives& resolved,
                              const DesignEvaluator& evaluator, const EvaluationRequest& request) {
  const Fidelity& f = request.fidelity == 1 && study.final_fidelity ? *study.final_fidelity : study.fidelity;
  const geometry::Design design = request.reference >= 0
                                      ? study.references.at(request.reference).design
                                      : apply_variables(study, request.x);
  const porosity::ClosureOptions closing = candidate_closure_options(study);
  Candidate c;
  if (std::isfinite(request.closure_value))  // closed by the requester: rebuilt, not solved again
    c.closure = std::make_shared<const porosity::ClosureResult>(
        porosity::rebuild_solved(design, request.closure_value, request.closure_model_offset, closing));
  else
    c = solve_candidate(design, closing);
  return evaluate_candidate(study, resolved, c, f, evaluator);
}

StudyResult run_study(const Study& study, const DesignEvaluator& evaluator,
                      search::EvaluationCache& cache, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.pareto && study.objectives.size() != 2)
    throw core::InputError(study.file.string(), "objectives", std::to_string(study.objectives.size()),
                           "exactly two [[objectives]] for a Pareto study");
  auto say = [&](const std::string& line, bool final) {
    if (options.progress) options.progress(line, final);
  };
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  StudyResult result;
  result.pareto = options.pareto;
  result.closure_key = closure_key(study.base);

  // 1. Objectives resolved once.
  const ResolvedObjectives resolved = resolve_objectives(study);
  for (std::size_t i = 0; i < resolved.objectives.size(); ++i) {
    result.objective_labels.push_back(resolved.label(i));
    result.objective_maximised.push_back(resolved.objectives[i]->sense == objectives::Sense::kMaximise);
  }

  // 2. The search problem: candidates closed once (memo), keyed by everything that changes them.
  CandidateMemo memo(study);
  // A problem at fidelity `level` (0 search, 1 final): evaluated here or, with options.remote, on a farm.
  auto problem_at = [&](int level) {
    const Fidelity& f = level == 1 ? *study.final_fidelity : study.fidelity;
    search::Problem p = make_problem(study, resolved, f, evaluator, memo);
    if (options.remote)
      p.evaluate = [&options, &memo, level](std::span<const double> x) {
        // The memo's closure (the one the key and admissibility used) travels with the request; a
        // candidate without a closure is answered here.
        const Candidate c = memo.get(x);
        if (!c.ok()) return outcome_without_closure(c);
        return options.remote(request_for(level, x, -1, *c.closure));
      };
    return p;
  };
  const search::Problem problem = problem_at(0);
  const double tol = study.search.constraint_tol;

  // 3. The search.
  std::vector<search::Record> history;
  std::vector<std::size_t> front;  // indices into history
  if (options.pareto) {
    search::ParetoOptions po = study.pareto;
    po.threads = options.threads;
    const bool bayes = study.front_method == FrontMethod::kBayes;
    const search::ParetoProgressFn report = [&](const search::ParetoProgress& s) {
          std::string line = "evaluations " + std::to_string(s.evaluations) + " (" +
                             std::to_string(s.cache_hits) + " cached), " +
                             (bayes ? "rounds " : "sub-problems ") + std::to_string(s.subproblems_done) +
                             "/" + std::to_string(bayes ? s.subproblems_total : po.subproblems);
          if (std::isfinite(s.best_f[0]))
            line += ", best " + study.objectives[0] + " " + format_value(resolved.raw(0, s.best_f[0])) +
                    ", best " + study.objectives[1] + " " + format_value(resolved.raw(1, s.best_f[1]));
          if (s.normalised) line += ", hypervolume " + format_value(s.hypervolume);
          say(line, false);
        };
    search::BayesOptions bo = study.bayes;
    bo.threads = options.threads;
    const search::ParetoResult r = study.front_method == FrontMethod::kBayes
                                       ? search::bayes_front(problem, {0, 1}, bo, &cache, report)
                                       : search::pareto_front(problem, {0, 1}, po, &cache, report);
    history = r.history;
    front = r.archive;
    result.status = r.status;
    result.message = r.message;
    result.evaluations = r.evaluations;
    result.cache_hits = r.cache_hits;
    result.hypervolume = r.hypervolume;
    result.hypervolume_sweep = r.hypervolume_sweep;
    result.reference_point = r.reference;
    result.normalisation = r.normalisation;
    result.anchors_widened = r.anchors_widened;
  } else {
    const auto x0 = variable_values(study, study.base);
    const search::SearchResult r = search::minimise(problem, 0, study.search, &cache, x0);
    history = r.history;
    result.status = r.status;
    result.message = r.message;
    for (std::size_t i = 0; i < history.size(); ++i)
      if (history[i].x == r.best.x && r.status != core::SolveStatus::kInfeasible) {
        front = {i};
        break;
      }
    for (const auto& h : history) (h.cached ? result.cache_hits : result.evaluations) += 1;
    result.returned_point_feasible = r.returned_point_feasible;
  }
  result.front = front;
  say("evaluations " + std::to_string(result.evaluations) + " (" + std::to_string(result.cache_hits) +
          " cached), front " + std::to_string(front.size()) + " designs" +
          (options.pareto ? ", hypervolume " + format_value(result.hypervolume) : ""),
      true);

  // 4. Reference designs at the search fidelity and, with a final fidelity, there too (cached like
  // candidates; evaluated concurrently). Each is closed once for both fidelities.
  const std::size_t nref = study.references.size();
  std::vector<Candidate> ref_candidates(nref);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int k = 0; k < static_cast<int>(nref); ++k)
    ref_candidates[std::size_t(k)] = solve_candidate(study.references[std::size_t(k)].design,
                                                     candidate_closure_options(study));
  auto reference_outcome = [&](std::size_t k, int level) {
    const Fidelity& f = level == 1 ? *study.final_fidelity : study.fidelity;
    const Candidate& c = ref_candidates[k];
    const std::string key = study_cache_key(study, c.solved(), {}, f);
    if (auto hit = cache.find(key)) return *hit;
    search::Outcome out =
        options.remote && c.ok() ? options.remote(request_for(level, {}, static_cast<int>(k), *c.closure))
                       : evaluate_candidate(study, resolved, c, f, evaluator);
    cache.store(key, out);
    return out;
  };
  const bool refs_final = study.final_fidelity.has_value();
  std::vector<search::Outcome> ref_search(nref), ref_final(refs_final ? nref : 0);
  {
    const int jobs = static_cast<int>(nref * (refs_final ? 2 : 1));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int j = 0; j < jobs; ++j) {
      const std::size_t k = static_cast<std::size_t>(j) % nref;
      if (static_cast<std::size_t>(j) < nref) ref_search[k] = reference_outcome(k, 0);
      else ref_final[k] = reference_outcome(k, 1);
    }
  }
  auto raw_objectives = [&](const search::Outcome& out) {
    std::vector<double> raw;
    for (std::size_t i = 0; out.ok && i < out.objectives.size(); ++i)
      raw.push_back(resolved.raw(i, out.objectives[i]));
    return raw;
  };
  for (std::size_t k = 0; k < nref; ++k) {
    ReferenceResult r;
    r.label = study.references[k].label;
    r.ok = ref_search[k].ok;
    r.objectives = raw_objectives(ref_search[k]);
    r.reason = ref_search[k].reason;
    if (refs_final) {
      r.final_ok = ref_final[k].ok;
      r.final_objectives = raw_objectives(ref_final[k]);
      r.final_reason = ref_final[k].reason;
    }
    if (r.ok && options.pareto && !front.empty() && r.objectives.size() == 2) {
      // Placement against the search-fidelity front, in the front's normalised minimised objectives.
      std::vector<search::Point2> members;
      for (std::size_t i : front)
        members.push_back(result.normalisation.normalise(
            search::Point2{history[i].outcome.objectives[0], history[i].outcome.objectives[1]}));
      r.normalised = result.normalisation.normalise(
          search::Point2{ref_search[k].objectives[0], ref_search[k].objectives[1]});
      r.placement = place_against_front(members, r.normalised);
      char line[256];
      std::snprintf(line, sizeof line,
                    "reference %s: %s by the front (gap %+.3f, nearest member %zu at %.3f, normalised)",
                    r.label.c_str(), r.placement->dominated ? "dominated" : "not dominated",
                    r.placement->gap, r.placement->nearest_member, r.placement->nearest);
      say(line, true);
    }
    result.references.push_back(std::move(r));
  }

  // 5. Multi-fidelity: the front again at the final fidelity.
  if (study.final_fidelity && !front.empty()) {
    const search::Problem final_problem = problem_at(1);
    search::Evaluator final_eval(final_problem, &cache);
    std::vector<search::Record> final_records(front.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (std::size_t k = 0; k < front.size(); ++k)
      final_records[k] = final_eval.evaluate(history[front[k]].x, static_cast<int>(k));
    if (options.pareto) {
      result.final_front = search::archive_of(final_problem, final_records, {0, 1}, tol);
      // The horizons differ, so the final front is normalised by its own extremes.
      result.final_normalisation = own_extremes(final_records, result.final_front);
      result.hypervolume_final = search::normalised_hypervolume(
          final_records, result.final_front, {0, 1}, result.final_normalisation, study.pareto.reference);
    }
    for (const auto& r : final_records)
      result.final_points.push_back(to_point(r, final_problem, tol, resolved, memo));
    result.final_evaluations = final_eval.evaluations();
    say("final fidelity: " + std::to_string(final_eval.evaluations()) + " evaluations" +
            (options.pareto ? ", hypervolume " + format_value(result.hypervolume_final) : ""),
        true);
  }

  // 6. The history in study units, and how the hypervolume grew along it.
  for (const auto& r : history) result.history.push_back(to_point(r, problem, tol, resolved, memo));
  if (options.pareto) {
    std::vector<search::Point2> seen;
    for (const auto& r : history) {
      if (r.feasible(problem, tol))
        seen.push_back(result.normalisation.normalise(
            search::Point2{r.outcome.objectives[0], r.outcome.objectives[1]}));
      result.hypervolume_trace.push_back(search::hypervolume_2d(seen, result.reference_point));
    }
  }
  result.cached_total = cache.size();
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace fgs::study
