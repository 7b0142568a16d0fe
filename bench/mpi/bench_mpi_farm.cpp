// Scheduling overhead of the MPI farm (study/mpi_farm.hpp) with a synthetic evaluation of known
// cost.
//
//   mpirun -np 3 build/bench/mpi/bench_mpi_farm --evals 200 --cost-ms 50 --slots 1
//   build/bench/mpi/bench_mpi_farm --evals 200 --cost-ms 50 --slots 2      one rank: threads only
//
// Rank 0 keeps every slot of the farm busy: as many requester threads as slots, each asking for the
// next of --evals evaluations as soon as its last one is back (the search's concurrent requests).
// Each worker slot "evaluates" by sleeping (--mode sleep) or spinning (--mode spin) for --cost-ms.
// With one rank the requester threads call the synthetic evaluation themselves (the threaded run).
//
// Reported per evaluation: the round trip seen by rank 0 minus the worker's own evaluation time
// (queueing, transfer and the polling latency of both sides), and the throughput loss
// wall * slots / evals - cost. Both are the farm's overhead; the first excludes a slow start.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "study/mpi_farm.hpp"

using namespace fgs;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  long evals = 200;
  double cost_ms = 50;
  int slots = 1;  ///< per worker rank (with one rank: threads)
  bool spin = false;
};

[[noreturn]] void usage(const char* what) {
  std::fprintf(stderr,
               "bench_mpi_farm: %s\nusage: bench_mpi_farm [--evals N] [--cost-ms MS] [--slots S] "
               "[--mode sleep|spin]\n",
               what);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage(("missing value of " + a).c_str());
    const char* v = argv[++i];
    if (a == "--evals")
      o.evals = std::atol(v);
    else if (a == "--cost-ms")
      o.cost_ms = std::atof(v);
    else if (a == "--slots")
      o.slots = std::atoi(v);
    else if (a == "--mode" && (std::strcmp(v, "sleep") == 0 || std::strcmp(v, "spin") == 0))
      o.spin = std::strcmp(v, "spin") == 0;
    else
      usage(("unknown option or value: " + a + " " + v).c_str());
  }
  if (o.evals < 1 || !(o.cost_ms >= 0) || o.slots < 1)
    usage("--evals >= 1, --cost-ms >= 0, --slots >= 1");
  return o;
}

/// The synthetic evaluation: its cost, then an outcome that depends on x only.
search::Outcome synthetic(const study::EvaluationRequest& r, const Options& o) {
  const auto start = Clock::now();
  const auto cost = std::chrono::duration<double, std::milli>(o.cost_ms);
  if (o.spin) {
    while (Clock::now() - start < cost) {
    }
  } else {
    std::this_thread::sleep_for(cost);
  }
  search::Outcome out;
  out.objectives = {r.x.empty() ? 0.0 : r.x[0], r.x.empty() ? 0.0 : -r.x[0]};
  out.time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

/// Keep `threads` requesters busy until `evals` evaluations are back; returns the wall time [s] and
/// checks every outcome.
double drive(int threads, long evals,
             const std::function<search::Outcome(const study::EvaluationRequest&)>& eval) {
  std::atomic<long> next{0}, wrong{0};
  const auto start = Clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (long i; (i = next.fetch_add(1)) < evals;) {
        study::EvaluationRequest r;
        r.x = {static_cast<double>(i), 0.5};
        const search::Outcome out = eval(r);
        if (!out.ok || out.objectives.size() != 2 || out.objectives[0] != static_cast<double>(i))
          wrong.fetch_add(1);
      }
    });
  for (auto& t : pool) t.join();
  if (wrong.load() > 0) {
    std::fprintf(stderr, "bench_mpi_farm: %ld wrong outcomes\n", wrong.load());
    std::exit(1);
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// One line; `per_eval_ms` < 0: no farm (one rank), so no round trip.
void report(int ranks, int slots, const Options& o, double wall, double per_eval_ms) {
  const double loss_ms = (wall * slots / o.evals) * 1e3 - o.cost_ms;
  char round_trip[32] = "-";
  if (per_eval_ms >= 0) std::snprintf(round_trip, sizeof round_trip, "%.3f ms", per_eval_ms);
  std::printf(
      "ranks %d  slots %d  evals %ld  cost %.1f ms (%s)  wall %.3f s  ideal %.3f s  "
      "overhead/eval: round trip %s, throughput %.3f ms  (%.3f %% of a 10 s evaluation)\n",
      ranks, slots, o.evals, o.cost_ms, o.spin ? "spin" : "sleep", wall,
      o.evals * o.cost_ms / 1e3 / slots, round_trip, loss_ms,
      100.0 * std::max(per_eval_ms, loss_ms) / 10000.0);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (!study::mpi_available() || !study::detect_mpi_launch().launched) {
    // One rank: the requester threads evaluate themselves.
    const double wall =
        drive(o.slots, o.evals, [&](const study::EvaluationRequest& r) { return synthetic(r, o); });
    report(1, o.slots, o, wall, -1.0);
    return 0;
  }
  study::MpiSession session;
  if (session.size() == 1) {
    const double wall =
        drive(o.slots, o.evals, [&](const study::EvaluationRequest& r) { return synthetic(r, o); });
    report(1, o.slots, o, wall, -1.0);
    return 0;
  }
  if (session.rank() != 0) {
    study::wire::Hello hello;
    hello.ok = true;
    hello.slots = o.slots;
    hello.text = "bench";
    study::serve_farm(session, hello,
                      [&](const study::EvaluationRequest& r) { return synthetic(r, o); });
    return 0;
  }
  study::FarmMaster farm(session, "bench");
  const double wall = drive(farm.slots(), o.evals,
                            [&](const study::EvaluationRequest& r) { return farm.evaluate(r); });
  const study::FarmStats s = farm.stats();
  farm.stop();
  report(session.size(), farm.slots(), o, wall, (s.round_trip_s - s.worker_s) / s.requests * 1e3);
  return 0;
}
