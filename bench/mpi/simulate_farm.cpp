// Discrete-event simulation of a study's evaluations on W farm workers, from a measured history.
//
//   build/bench/mpi/simulate_farm results/run/history.csv --chains 2 --workers 16,64,256
//
// The history (a run folder's history.csv) gives the per-evaluation times (time_s of its fresh
// records) and, for the replay, the run's own schedule (--chains: that study's [pareto] chains).
// The search's concurrency is what the ε-constraint driver allows (src/search/pareto.cpp): the
// initial Latin hypercube all at once, then the two anchors as two sequential streams, then
// `chains` sequential chains of sub-problems (chain c runs sub-problems c*K/C .. (c+1)*K/C - 1), a
// barrier between the three phases. A record served from the cache costs nothing; every fresh
// evaluation costs its time plus --overhead-ms (the farm's per-evaluation overhead,
// bench_mpi_farm). Workers take the oldest ready evaluation (dynamic).
// --mean-s rescales the measured times to that mean (their spread kept), e.g. to CPU seconds per
// evaluation on an idle core when the history was measured on a loaded machine.
//
// Schedules simulated:
//   replay         the history itself (its own times and cache hits); also the simulated time at
//                  which the archive of the evaluations done so far reaches 90 / 99 / 100 % of the
//                  run's final hypervolume (normalised by the final front's extremes, reference
//                  1.1, 1.1; --sense gives each objective's direction)
//   epsilon        a study's budget and batch sizes (--initial, --anchor-evals, --subproblems,
//                  --sweep-evals, --plan-chains; default: the default study's 7, 6, 6, 5, 2), times
//                  drawn from the history's (bootstrap)
//   epsilon-wide   the same with initial samples and chains (one sub-problem each) = W
//   surrogate-q    a batch method: an initial design of W points, then --rounds rounds of q = W
//                  proposals each (a barrier per round)
// Output: makespan (time to the whole front) in seconds and in mean evaluation times, and the
// workers' utilisation (busy time / (W x makespan)), means over --replicates draws.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <numeric>
#include <queue>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/csv.hpp"
#include "io/run_folder.hpp"
#include "search/pareto.hpp"

namespace {

/// One evaluation of a schedule: its cost (0: a cache hit) and, for the replay, its objectives.
struct Eval {
  double cost = 0;
  bool feasible = false;
  std::array<double, 2> f{0, 0};  ///< minimised form
};
using Stream = std::vector<Eval>;   ///< evaluated one after the other
using Phase = std::vector<Stream>;  ///< streams run concurrently; a barrier after the phase
using Schedule = std::vector<Phase>;

struct Result {
  double makespan = 0, busy = 0;
  std::vector<std::pair<double, const Eval*>> done;  ///< completion time of every evaluation
};

/// Run `schedule` on `workers` workers: each phase's streams offer their next evaluation once the
/// previous one is done; a free worker takes the one that became ready first.
Result simulate(const Schedule& schedule, int workers, double overhead) {
  Result r;
  double t0 = 0;  // start of the phase
  for (const Phase& phase : schedule) {
    using Ready = std::pair<double, std::size_t>;  // ready time, stream
    std::priority_queue<Ready, std::vector<Ready>, std::greater<>> ready;
    std::vector<std::size_t> next(phase.size(), 0);
    for (std::size_t s = 0; s < phase.size(); ++s)
      if (!phase[s].empty()) ready.push({t0, s});
    // Worker free times.
    std::priority_queue<double, std::vector<double>, std::greater<>> free;
    for (int w = 0; w < workers; ++w) free.push(t0);
    double end = t0;
    // Completions not yet turned into ready events, by time.
    using Done = std::pair<double, std::size_t>;
    std::priority_queue<Done, std::vector<Done>, std::greater<>> pending;
    while (!ready.empty() || !pending.empty()) {
      if (ready.empty() || (!pending.empty() && pending.top().first <= ready.top().first)) {
        const auto [t, s] = pending.top();
        pending.pop();
        if (next[s] < phase[s].size()) ready.push({t, s});
        continue;
      }
      const auto [t_ready, s] = ready.top();
      const Eval& e = phase[s][next[s]++];
      if (e.cost <= 0) {  // a cache hit: done at once, no worker
        r.done.push_back({t_ready, &e});
        ready.pop();
        if (next[s] < phase[s].size()) ready.push({t_ready, s});
        continue;
      }
      // A worker is needed: the next completion may make an earlier-ready stream available first,
      // but dispatch is in ready order, which is what the farm does.
      ready.pop();
      const double w_free = free.top();
      free.pop();
      const double start = std::max(t_ready, w_free);
      const double finish = start + e.cost + overhead;
      r.busy += e.cost + overhead;
      r.done.push_back({finish, &e});
      free.push(finish);
      pending.push({finish, s});
      end = std::max(end, finish);
    }
    t0 = end;
  }
  r.makespan = t0;
  return r;
}

/// Normalised hypervolume of the feasible evaluations in `evals` (minimised), with `norm`.
double hypervolume(const std::vector<const Eval*>& evals, const fgs::search::Normalisation& norm) {
  std::vector<fgs::search::Point2> p;
  for (const Eval* e : evals)
    if (e->feasible) p.push_back(norm.normalise(fgs::search::Point2{e->f[0], e->f[1]}));
  return fgs::search::hypervolume_2d(p, {1.1, 1.1});
}

std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> v;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) v.push_back(std::atoi(item.c_str()));
  return v;
}

[[noreturn]] void usage(const std::string& what) {
  std::fprintf(
      stderr,
      "simulate_farm: %s\nusage: simulate_farm history.csv [--chains C] [--workers 16,64,256] "
      "[--overhead-ms MS] [--mean-s S] [--sense max,min] [--initial N] [--anchor-evals E] "
      "[--subproblems K] "
      "[--plan-chains C] [--sweep-evals E] [--rounds R] [--replicates N] [--seed S]\n",
      what.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) usage("no history");
  const std::string path = argv[1];
  int chains = 2, plan_chains = 2, initial = 7, anchor_evals = 6, subproblems = 6, sweep_evals = 5,
      rounds = 4;
  int replicates = 200;
  unsigned seed = 1;
  double overhead = 0, mean_s = 0;
  std::vector<int> workers = {16, 64, 256};
  std::string sense = "max,min";
  for (int i = 2; i < argc; i += 2) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage("missing value of " + a);
    const std::string v = argv[i + 1];
    if (a == "--chains")
      chains = std::atoi(v.c_str());
    else if (a == "--plan-chains")
      plan_chains = std::atoi(v.c_str());
    else if (a == "--workers")
      workers = parse_ints(v);
    else if (a == "--mean-s")
      mean_s = std::atof(v.c_str());
    else if (a == "--overhead-ms")
      overhead = std::atof(v.c_str()) / 1e3;
    else if (a == "--sense")
      sense = v;
    else if (a == "--initial")
      initial = std::atoi(v.c_str());
    else if (a == "--anchor-evals")
      anchor_evals = std::atoi(v.c_str());
    else if (a == "--subproblems")
      subproblems = std::atoi(v.c_str());
    else if (a == "--sweep-evals")
      sweep_evals = std::atoi(v.c_str());
    else if (a == "--rounds")
      rounds = std::atoi(v.c_str());
    else if (a == "--replicates")
      replicates = std::atoi(v.c_str());
    else if (a == "--seed")
      seed = static_cast<unsigned>(std::atol(v.c_str()));
    else
      usage("unknown option " + a);
  }
  if (chains < 1 || plan_chains < 1 || workers.empty() ||
      std::any_of(workers.begin(), workers.end(), [](int w) { return w < 1; }))
    usage("--chains >= 1 and --workers >= 1");
  if (sense != "max,min" && sense != "min,max" && sense != "min,min" && sense != "max,max")
    usage("--sense: two of max / min, comma-separated");
  const double s0 = sense.rfind("max", 0) == 0 ? -1 : 1;
  const double s1 = sense.size() >= 3 && sense.compare(sense.size() - 3, 3, "max") == 0 ? -1 : 1;

  // The history: task, cached, time_s, feasible and the two objective columns before "feasible".
  const auto rows = fgs::io::parse_csv(fgs::io::read_file(path));
  if (rows.size() < 2) usage(path + ": no records");
  const auto& h = rows[0];
  auto col = [&](const std::string& name) -> std::size_t {
    const auto it = std::find(h.begin(), h.end(), name);
    if (it == h.end()) usage(path + ": no column " + name);
    return static_cast<std::size_t>(it - h.begin());
  };
  const std::size_t c_task = col("task"), c_cached = col("cached"), c_time = col("time_s"),
                    c_feasible = col("feasible");
  if (c_feasible < 2) usage(path + ": no objective columns before feasible");
  const std::size_t c_f0 = c_feasible - 2, c_f1 = c_feasible - 1;

  struct Rec {
    int task;
    Eval e;
  };
  std::vector<Rec> recs;
  std::vector<double> times;  // fresh evaluations' times
  int max_task = -1;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    if (r.size() < h.size()) continue;
    Rec rec;
    rec.task = std::atoi(r[c_task].c_str());
    const bool cached = r[c_cached] == "1";
    rec.e.cost = cached ? 0 : std::atof(r[c_time].c_str());
    rec.e.feasible = r[c_feasible] == "1";
    if (rec.e.feasible)
      rec.e.f = {s0 * std::atof(r[c_f0].c_str()), s1 * std::atof(r[c_f1].c_str())};
    if (!cached) times.push_back(rec.e.cost);
    max_task = std::max(max_task, rec.task);
    recs.push_back(rec);
  }
  if (times.empty()) usage(path + ": no fresh evaluations (every record came from the cache)");
  double mean = std::accumulate(times.begin(), times.end(), 0.0) / times.size();
  if (mean_s > 0) {
    // Keep the distribution's shape, rescaled to the given mean (e.g. CPU seconds on an idle core
    // when the history's wall times were measured on a loaded machine).
    std::printf("times rescaled by %.4f: measured mean %.2f s -> %.2f s\n", mean_s / mean, mean,
                mean_s);
    for (auto& x : times) x *= mean_s / mean;
    for (auto& r : recs) r.e.cost *= mean_s / mean;
    mean = mean_s;
  }
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  std::printf(
      "history %s: %zu records, %zu fresh; time per evaluation mean %.2f s, min %.2f, median "
      "%.2f, max %.2f s; overhead %.1f ms per evaluation\n",
      path.c_str(), recs.size(), times.size(), mean, sorted.front(), sorted[sorted.size() / 2],
      sorted.back(), overhead * 1e3);

  // The replay: the run's own schedule.
  {
    const int K = max_task + 1;
    const int C = std::min(chains, std::max(K, 1));
    Schedule s(3);
    s[1].resize(2);
    s[2].resize(C);
    for (const Rec& r : recs) {
      if (r.task == -3)
        s[0].push_back({r.e});
      else if (r.task == -1 || r.task == -2)
        s[1][-1 - r.task].push_back(r.e);
      else if (r.task >= 0) {
        int c = 0;
        while (c + 1 < C && (c + 1) * K / C <= r.task) ++c;
        s[2][c].push_back(r.e);
      }
    }
    // The final front's extremes normalise every hypervolume.
    std::vector<const Eval*> all;
    for (const auto& phase : s)
      for (const auto& stream : phase)
        for (const auto& e : stream) all.push_back(&e);
    std::vector<fgs::search::Point2> pts;
    for (const Eval* e : all)
      if (e->feasible) pts.push_back({e->f[0], e->f[1]});
    const auto front = fgs::search::non_dominated(pts);
    fgs::search::Normalisation norm;
    if (!front.empty()) {
      norm.ideal = {pts[front.front()][0], pts[front.back()][1]};
      norm.nadir = {pts[front.back()][0], pts[front.front()][1]};
      for (int i = 0; i < 2; ++i)
        if (!(norm.nadir[i] > norm.ideal[i])) norm.nadir[i] = norm.ideal[i] + 1;
    }
    const double hv_final = hypervolume(all, norm);
    std::printf(
        "\nreplay (K = %d sub-problems in %d chains, final hypervolume %.4f of the run's own "
        "front)\n",
        K, C, hv_final);
    std::printf("%8s %12s %10s %12s %12s %12s %12s\n", "workers", "makespan s", "/ mean",
                "utilisation", "90% HV s", "99% HV s", "100% HV s");
    std::vector<int> ws = workers;
    ws.insert(ws.begin(), {1, 2});
    for (int w : ws) {
      Result r = simulate(s, w, overhead);
      std::sort(r.done.begin(), r.done.end(),
                [](const auto& a, const auto& b) { return a.first < b.first; });
      double at[3] = {NAN, NAN, NAN};
      const double levels[3] = {0.9, 0.99, 1.0 - 1e-12};
      std::vector<const Eval*> so_far;
      for (const auto& [t, e] : r.done) {
        so_far.push_back(e);
        const double hv = hypervolume(so_far, norm);
        for (int k = 0; k < 3; ++k)
          if (std::isnan(at[k]) && hv >= levels[k] * hv_final) at[k] = t;
      }
      std::printf("%8d %12.1f %10.2f %11.1f%% %12.1f %12.1f %12.1f\n", w, r.makespan,
                  r.makespan / mean, 100.0 * r.busy / (w * r.makespan), at[0], at[1], at[2]);
    }
  }

  // Synthetic schedules with times drawn from the history's.
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, times.size() - 1);
  auto draw = [&] { return Eval{times[pick(rng)], false, {0, 0}}; };
  auto epsilon = [&](int n0, int K, int C, int Ea, int Es) {
    Schedule s(3);
    for (int i = 0; i < n0; ++i) s[0].push_back({draw()});
    s[1].resize(2);
    for (auto& anchor : s[1])
      for (int i = 0; i < 2 * Ea; ++i) anchor.push_back(draw());  // two stages per anchor
    s[2].resize(C);
    for (int c = 0; c < C; ++c)
      for (int k = c * K / C; k < (c + 1) * K / C; ++k)
        for (int i = 0; i < Es; ++i) s[2][c].push_back(draw());
    return s;
  };
  auto surrogate = [&](int n0, int q, int R) {
    Schedule s;
    s.push_back({});
    for (int i = 0; i < n0; ++i) s.back().push_back({draw()});
    for (int r = 0; r < R; ++r) {
      s.push_back({});
      for (int i = 0; i < q; ++i) s.back().push_back({draw()});
    }
    return s;
  };
  struct Plan {
    std::string name;
    std::function<Schedule(int)> make;
    std::function<long(int)> budget;
  };
  const std::vector<Plan> plans = {
      {"epsilon (study: " + std::to_string(initial) + " initial, " + std::to_string(subproblems) +
           " sub-problems in " + std::to_string(plan_chains) + " chains)",
       [&](int) { return epsilon(initial, subproblems, plan_chains, anchor_evals, sweep_evals); },
       [&](int) { return long(initial) + 4L * anchor_evals + long(subproblems) * sweep_evals; }},
      {"epsilon-wide (W initial, W sub-problems in W chains)",
       [&](int w) { return epsilon(w, w, w, anchor_evals, sweep_evals); },
       [&](int w) { return long(w) + 4L * anchor_evals + long(w) * sweep_evals; }},
      {"surrogate-q (W initial, " + std::to_string(rounds) + " rounds of q = W)",
       [&](int w) { return surrogate(w, w, rounds); },
       [&](int w) { return long(w) * (rounds + 1); }},
  };
  for (const Plan& plan : plans) {
    std::printf("\n%s, %d draws\n", plan.name.c_str(), replicates);
    std::printf("%8s %10s %12s %10s %12s %14s\n", "workers", "budget", "makespan s", "/ mean",
                "utilisation", "evals / hour");
    for (int w : workers) {
      double makespan = 0, util = 0;
      for (int k = 0; k < replicates; ++k) {
        const Result r = simulate(plan.make(w), w, overhead);
        makespan += r.makespan / replicates;
        util += r.busy / (w * r.makespan) / replicates;
      }
      const long b = plan.budget(w);
      std::printf("%8d %10ld %12.1f %10.2f %11.1f%% %14.0f\n", w, b, makespan, makespan / mean,
                  100.0 * util, b / makespan * 3600);
    }
  }
  return 0;
}
