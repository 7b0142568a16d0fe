// bench_search_real: hypervolume of the epsilon-constraint search (or, with --bayes-evals N, the
// Gaussian-process search with a budget of N) against random and Latin-hypercube sampling at an equal
// number of evaluations, on the real coupled evaluator (FE + regeneration) at a study's search
// fidelity (the reduced horizon), and evaluations per hour.
//
//   build/bench/search/bench_search_real designs/studies/femur_axial_radial.toml --bayes-evals 24
//       --batch-size 2 --threads 2 --cache results/bench-search-bayes.cache   (the study's [bayes] table, budget 24)
//   build/bench/search/bench_search_real designs/studies/femur_axial_radial.toml
//       --anchor-evals 3 --subproblems 4 --sweep-evals 3 --threads 2 --cache results/bench-search.cache
//   (one command line; --stop-file F: when F exists, sampling stops and both samples are cut to the
//   longest prefix evaluated for both, so an equal budget is still compared)
//
// 1. The study's Pareto search with the budget given here (its initial Latin-hypercube design of
//    --initial-samples points, default the study's pareto.initial_samples, then each anchor stage
//    --anchor-evals, then --subproblems epsilon sub-problems of --sweep-evals each); its budget B is the number of distinct
//    points it evaluated (fresh or from the cache, so a rerun measures the same B).
// 2. B uniform random points and B Latin-hypercube points in the variables' box (seeded, evaluated
//    concurrently, results in sample order whatever the thread count).
// 3. One normalisation for all three methods: ideal = the best value of each objective over every
//    feasible point of the three, nadir = the worst value over the non-dominated set of their union;
//    reference point = the study's [pareto] reference. Hypervolume of each method's own
//    non-dominated set in that box.
// 4. With --mf-bayes-evals N --low-samples M --low-days D (and --bayes-evals): the multi-fidelity
//    arm. M Latin-hypercube points (their own seed) at the study's fidelity cut to D days (and, with
//    --low-stimulus elastic|poroelastic, with that stimulus), then the
//    Gaussian-process search with N points at the study's fidelity, whose objective models are then
//    co-kriging models over both (search::bayes_front's low_fidelity). It joins the normalisation;
//    its cost (the low-fidelity points' CPU time included) is printed beside the others'.
// Every evaluation goes through the study's evaluation cache (key: solved design + fidelity + seeds),
// so an interrupted bench resumes and methods share identical designs. Output: key=value lines on
// stdout (script-friendly), progress on stderr, optionally every point as CSV (--csv).
// Timing: wall time and process CPU time per phase; evaluations run one per thread, so CPU seconds
// per fresh evaluation is the evaluation's cost on an idle core, whatever else loads the machine.
#include <sys/resource.h>

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "evaluate/evaluator.hpp"
#include "io/study_io.hpp"
#include "study/candidates.hpp"
#include "objectives/objective.hpp"
#include "search/bayes.hpp"
#include "search/cache.hpp"
#include "search/evaluator.hpp"
#include "search/pareto.hpp"

using namespace fgs;
using search::Point2;

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<std::vector<double>> random_points(const search::Problem& p, long count,
                                               std::uint64_t seed) {
  core::Rng rng(seed, 11);
  std::vector<std::vector<double>> xs(count, std::vector<double>(p.variables.size()));
  for (auto& x : xs)
    for (std::size_t d = 0; d < x.size(); ++d)
      x[d] = p.variables[d].lower + rng.uniform() * (p.variables[d].upper - p.variables[d].lower);
  return xs;
}

std::vector<std::vector<double>> latin_hypercube(const search::Problem& p, long count,
                                                 std::uint64_t seed) {
  core::Rng rng(seed, 12);
  const std::size_t n = p.variables.size();
  std::vector<std::vector<double>> xs(count, std::vector<double>(n));
  for (std::size_t d = 0; d < n; ++d) {
    std::vector<long> perm(count);
    for (long i = 0; i < count; ++i) perm[i] = i;
    for (long i = count - 1; i > 0; --i)
      std::swap(perm[i], perm[rng.below(static_cast<std::uint32_t>(i + 1))]);
    for (long i = 0; i < count; ++i) {
      const double u = (perm[i] + rng.uniform()) / count;
      xs[i][d] = p.variables[d].lower + u * (p.variables[d].upper - p.variables[d].lower);
    }
  }
  return xs;
}

struct Method {
  std::string name;
  std::vector<search::Record> records;  ///< distinct points, in a thread-count-independent order
  double wall_s = 0, cpu_s = 0;
  long fresh = 0;
};

/// Distinct points of a history (first occurrence kept, order kept).
std::vector<search::Record> distinct(const std::vector<search::Record>& history) {
  std::set<std::vector<double>> seen;
  std::vector<search::Record> out;
  for (const auto& r : history)
    if (seen.insert(r.x).second) out.push_back(r);
  return out;
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_search_real STUDY.toml [--anchor-evals N] [--subproblems K] "
               "[--sweep-evals N] [--chains C] [--initial-samples N] [--bayes-evals N] [--batch-size Q] [--threads T] [--seed S] "
               "[--cache FILE] [--csv FILE] "
               "[--stop-file FILE] [--mf-bayes-evals N --low-samples M --low-days D [--low-stimulus elastic|poroelastic]]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string study_path = argv[1];
  int anchor_evals = 3, subproblems = 4, sweep_evals = 3, chains = 2, threads = 2;
  int initial_samples = -2;  // -2: the study's pareto.initial_samples (or bayes.initial_samples)
  int bayes_evals = 0;       // > 0: the Gaussian-process search with this budget instead of epsilon
  int batch_size = 0;        // the Gaussian-process search's q (0: the study's bayes.batch_size)
  int mf_bayes_evals = 0, low_samples = 0, low_days = 0;  // the multi-fidelity arm (4. above)
  std::string low_stimulus;                               // "": the study's
  std::uint64_t seed = 1;
  std::string cache_path = "results/bench-search-real.cache", csv_path, stop_file;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--anchor-evals") anchor_evals = std::atoi(value.c_str());
    else if (key == "--subproblems") subproblems = std::atoi(value.c_str());
    else if (key == "--sweep-evals") sweep_evals = std::atoi(value.c_str());
    else if (key == "--chains") chains = std::atoi(value.c_str());
    else if (key == "--initial-samples") initial_samples = std::atoi(value.c_str());
    else if (key == "--bayes-evals") bayes_evals = std::atoi(value.c_str());
    else if (key == "--batch-size") batch_size = std::atoi(value.c_str());
    else if (key == "--threads") threads = std::atoi(value.c_str());
    else if (key == "--seed") seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (key == "--cache") cache_path = value;
    else if (key == "--csv") csv_path = value;
    else if (key == "--stop-file") stop_file = value;
    else if (key == "--mf-bayes-evals") mf_bayes_evals = std::atoi(value.c_str());
    else if (key == "--low-samples") low_samples = std::atoi(value.c_str());
    else if (key == "--low-days") low_days = std::atoi(value.c_str());
    else if (key == "--low-stimulus") low_stimulus = value;
    else return usage();
  }
  if (anchor_evals < 1 || subproblems < 1 || sweep_evals < 1 || chains < 1 || threads < 1 ||
      initial_samples < -2 || bayes_evals < 0 || batch_size < 0 || mf_bayes_evals < 0 ||
      (mf_bayes_evals > 0 && (bayes_evals == 0 || low_samples < 2 || low_days < 1)) ||
      !(low_stimulus.empty() || low_stimulus == "elastic" || low_stimulus == "poroelastic"))
    return usage();

  try {
    const study::Study study = io::load_study(study_path);
    if (study.objectives.size() != 2) {
      std::fprintf(stderr, "%s: a Pareto study with two objectives is needed\n", study_path.c_str());
      return 2;
    }
    const study::DesignEvaluator evaluator = study::coupled_evaluator(study.defect);
    const study::ResolvedObjectives resolved = study::resolve_objectives(study);
    study::CandidateMemo memo(study);
    const search::Problem problem =
        study::make_problem(study, resolved, study.fidelity, evaluator, memo);
    search::FileCache cache(cache_path);
    std::fprintf(stderr, "cache %s: %zu evaluations loaded\n", cache_path.c_str(), cache.loaded());
    const double tol = study.search.constraint_tol;
    auto raw = [&](std::size_t i, double minimised) {
      return objectives::as_minimised(*objectives::find_objective(study.objectives[i]), minimised);
    };

    // The study's [bayes] settings with this bench's budget, threads, seed, q and initial design, for
    // both Gaussian-process arms (--seed draws the search's initial design and pool as it draws the
    // samplers').
    auto bayes_options = [&](int evaluations) {
      search::BayesOptions bo = study.bayes;
      bo.max_evaluations = evaluations;
      bo.threads = threads;
      bo.seed = seed;
      if (batch_size > 0) bo.batch_size = batch_size;
      if (initial_samples >= -1) bo.initial_samples = initial_samples;
      return bo;
    };

    std::vector<Method> methods;
    // 1. The search: the Gaussian-process one with --bayes-evals, else the epsilon-constraint sweep.
    {
      const bool bayes = bayes_evals > 0;
      auto report = [&](const search::ParetoProgress& s) {
        std::fprintf(stderr, "search: %ld fresh, %ld cached, %s %d/%d, front %zu\n", s.evaluations,
                     s.cache_hits, bayes ? "rounds" : "sub-problems", s.subproblems_done,
                     s.subproblems_total, s.front_size);
      };
      const double w0 = now_seconds(), c0 = cpu_seconds();
      search::ParetoResult r;
      if (bayes) {
        r = search::bayes_front(problem, {0, 1}, bayes_options(bayes_evals), &cache, report);
      } else {
        search::ParetoOptions po = study.pareto;
        po.anchor_search.max_evaluations = anchor_evals;
        po.sweep_search.max_evaluations = sweep_evals;
        po.subproblems = subproblems;
        po.chains = chains;
        po.threads = threads;
        if (initial_samples >= -1) po.initial_samples = initial_samples;
        r = search::pareto_front(problem, {0, 1}, po, &cache, report);
      }
      Method m{bayes ? "bayes_search" : "epsilon_search", distinct(r.history), now_seconds() - w0,
               cpu_seconds() - c0, r.evaluations};
      std::printf("search_status=%s message=\"%s\" history=%zu distinct=%zu fresh=%ld cached=%ld "
                  "own_hypervolume=%.4f initial_samples=%zu\n",
                  core::to_string(r.status), r.message.c_str(), r.history.size(), m.records.size(),
                  r.evaluations, r.cache_hits, r.hypervolume, r.initial_samples);
      methods.push_back(std::move(m));
    }
    const long budget = static_cast<long>(methods[0].records.size());

    // 2. Random and Latin-hypercube samples of the same size, interleaved so that a partial run
    //    has spent the same on both.
    {
      const auto rnd = random_points(problem, budget, seed);
      const auto lhs = latin_hypercube(problem, budget, seed);
      std::vector<search::Record> out(2 * budget);
      search::Evaluator ev(problem, &cache);
      std::mutex print;
      long done = 0;
      const double w0 = now_seconds(), c0 = cpu_seconds();
      std::vector<char> evaluated(2 * budget, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (long j = 0; j < 2 * budget; ++j) {
        if (!stop_file.empty() && std::ifstream(stop_file).good()) ev.request_stop();
        if (ev.stop_requested()) continue;
        const auto& x = (j % 2 == 0 ? rnd : lhs)[j / 2];
        out[j] = ev.evaluate(x, static_cast<int>(j % 2));
        std::lock_guard lock(print);
        evaluated[j] = 1;
        ++done;
        std::fprintf(stderr, "sampling: %ld/%ld (%ld fresh), %.0f s\n", done, 2 * budget,
                     ev.evaluations(), now_seconds() - w0);
      }
      const double wall = now_seconds() - w0, cpu = cpu_seconds() - c0;
      long pairs = 0;  // longest prefix of sample pairs evaluated for both methods
      while (pairs < budget && evaluated[2 * pairs] && evaluated[2 * pairs + 1]) ++pairs;
      if (pairs < budget)
        std::printf("sampling stopped: both samples cut to their first %ld points (search: %ld)\n",
                    pairs, budget);
      for (int k = 0; k < 2; ++k) {
        Method m{k == 0 ? "random" : "latin_hypercube", {}, wall, cpu, ev.evaluations()};
        for (long j = k; j < 2 * pairs; j += 2) m.records.push_back(out[j]);
        methods.push_back(std::move(m));
      }
    }

    // 4. The multi-fidelity arm: the low-fidelity sample, then the search told about it.
    if (mf_bayes_evals > 0) {
      study::Fidelity low = study.fidelity;
      low.fidelity.horizon_days = low_days;
      if (!low_stimulus.empty())
        low.fidelity.stimulus = low_stimulus == "elastic" ? evaluate::StimulusModel::kElasticDrained
                                                          : evaluate::StimulusModel::kPoroelastic;
      const search::Problem low_problem = study::make_problem(study, resolved, low, evaluator, memo);
      const auto xs = latin_hypercube(low_problem, low_samples, seed + 1000);
      std::vector<search::Record> low_records(xs.size());
      search::Evaluator ev(low_problem, &cache);
      const double w0 = now_seconds(), c0 = cpu_seconds();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (long j = 0; j < static_cast<long>(xs.size()); ++j) low_records[j] = ev.evaluate(xs[j], -4);
      const double low_wall = now_seconds() - w0, low_cpu = cpu_seconds() - c0;
      double low_eval_wall = 0;  // each evaluation's own wall time (from the cache when cached)
      for (const auto& r : low_records) low_eval_wall += r.outcome.time_s;
      std::printf("low_fidelity stimulus=%s days=%d samples=%zu fresh=%ld wall_s=%.0f cpu_s=%.0f sum_evaluation_wall_s=%.0f\n",
                  evaluate::to_string(low.fidelity.stimulus), low_days, xs.size(), ev.evaluations(), low_wall,
                  low_cpu, low_eval_wall);
      const search::BayesOptions bo = bayes_options(mf_bayes_evals);
      const double w1 = now_seconds(), c1 = cpu_seconds();
      const search::ParetoResult r = search::bayes_front(
          problem, {0, 1}, bo, &cache,
          [](const search::ParetoProgress& p) {
            std::fprintf(stderr, "multi-fidelity search: %ld fresh, %ld cached, rounds %d/%d, front %zu\n",
                         p.evaluations, p.cache_hits, p.subproblems_done, p.subproblems_total, p.front_size);
          },
          low_records);
      Method m{"bayes_multi_fidelity", distinct(r.history), now_seconds() - w1 + low_wall,
               cpu_seconds() - c1 + low_cpu, r.evaluations + ev.evaluations()};
      std::printf("multi_fidelity_search status=%s history=%zu fresh=%ld cached=%ld wall_s=%.0f cpu_s=%.0f "
                  "(low-fidelity sample included)\n",
                  core::to_string(r.status), r.history.size(), r.evaluations, r.cache_hits, m.wall_s, m.cpu_s);
      methods.push_back(std::move(m));
    }

    // 3. One normalisation and reference point for every method.
    std::vector<Point2> all;
    for (const auto& m : methods)
      for (const auto& r : m.records)
        if (r.feasible(problem, tol)) all.push_back({r.outcome.objectives[0], r.outcome.objectives[1]});
    if (all.empty()) {
      std::printf("no feasible evaluation\n");
      return 1;
    }
    search::Normalisation norm;
    norm.ideal = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    norm.nadir = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (const auto& p : all)
      for (int i = 0; i < 2; ++i) norm.ideal[i] = std::min(norm.ideal[i], p[i]);
    for (std::size_t k : search::non_dominated(all))
      for (int i = 0; i < 2; ++i) norm.nadir[i] = std::max(norm.nadir[i], all[k][i]);
    for (int i = 0; i < 2; ++i)
      if (!(norm.nadir[i] > norm.ideal[i])) norm.nadir[i] = norm.ideal[i] + 1;
    const Point2 ref = study.pareto.reference;
    std::printf("study=%s budget=%ld reference=%.3g,%.3g ideal_%s=%.5g ideal_%s=%.5g nadir_%s=%.5g "
                "nadir_%s=%.5g (raw units)\n",
                study.name.c_str(), budget, ref[0], ref[1], study.objectives[0].c_str(),
                raw(0, norm.ideal[0]), study.objectives[1].c_str(), raw(1, norm.ideal[1]),
                study.objectives[0].c_str(), raw(0, norm.nadir[0]), study.objectives[1].c_str(),
                raw(1, norm.nadir[1]));
    for (const auto& m : methods) {
      std::vector<Point2> pts;
      for (const auto& r : m.records)
        if (r.feasible(problem, tol))
          pts.push_back(norm.normalise(Point2{r.outcome.objectives[0], r.outcome.objectives[1]}));
      const auto front = search::non_dominated(pts);
      double eval_wall = 0;
      for (const auto& r : m.records) eval_wall += r.outcome.time_s;
      std::printf("method=%s evaluations=%zu feasible=%zu front=%zu hypervolume=%.4f "
                  "sum_evaluation_wall_s=%.0f\n",
                  m.name.c_str(), m.records.size(), pts.size(), front.size(),
                  search::hypervolume_2d(pts, ref), eval_wall);
    }
    // Throughput of the sampling phase (fresh evaluations only; the search may have been cached).
    const Method& s = methods[1];
    if (s.fresh > 0)
      std::printf("throughput threads=%d fresh=%ld wall_s=%.0f evals_per_hour=%.1f cpu_s_per_eval=%.1f "
                  "idle_core_evals_per_hour=%.1f\n",
                  threads, s.fresh, s.wall_s, s.fresh / s.wall_s * 3600, s.cpu_s / s.fresh,
                  3600 / (s.cpu_s / s.fresh));
    if (methods[0].fresh > 0)
      std::printf("search_throughput fresh=%ld wall_s=%.0f evals_per_hour=%.1f cpu_s_per_eval=%.1f\n",
                  methods[0].fresh, methods[0].wall_s, methods[0].fresh / methods[0].wall_s * 3600,
                  methods[0].cpu_s / methods[0].fresh);

    if (!csv_path.empty()) {
      std::ofstream csv(csv_path);
      csv << "method,index";
      for (const auto& v : problem.variables) csv << "," << v.name;
      csv << "," << study.objectives[0] << "," << study.objectives[1] << ",feasible,time_s\n";
      for (const auto& m : methods)
        for (std::size_t k = 0; k < m.records.size(); ++k) {
          const auto& r = m.records[k];
          csv << m.name << "," << k;
          for (double v : r.x) csv << "," << v;
          const bool ok = r.outcome.ok && r.outcome.objectives.size() == 2;
          csv << "," << (ok ? raw(0, r.outcome.objectives[0]) : NAN) << ","
              << (ok ? raw(1, r.outcome.objectives[1]) : NAN) << "," << r.feasible(problem, tol)
              << "," << r.outcome.time_s << "\n";
        }
    }
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
