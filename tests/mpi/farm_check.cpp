// The farm itself under mpirun (-np 3), with a synthetic handler: rank r offers r slots; rank 0
// asks from 8 threads at once; every outcome must be the one of its own request (no mix-up between
// concurrent requests, slots and ranks), a handler that throws must give an infeasible outcome with
// the reason (the job goes on), and a stopped farm must refuse further requests. Exit status 0 when
// every check holds (ctest: MpiFarm.ChecksUnderMpirun).
#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "study/mpi_farm.hpp"

using namespace fgs;

namespace {

search::Outcome handler(const study::EvaluationRequest& r) {
  if (r.reference >= 0) {
    search::Outcome out;
    out.objectives = {-static_cast<double>(r.reference), 0};
    return out;
  }
  const long i = static_cast<long>(r.x.at(0));
  if (i % 7 == 3) throw std::runtime_error("synthetic failure " + std::to_string(i));
  // A few milliseconds that differ between requests, so outcomes come back out of order.
  std::this_thread::sleep_for(std::chrono::microseconds(200 * (i % 11)));
  search::Outcome out;
  out.objectives = {2.0 * i, r.x.at(1)};
  out.constraints = {static_cast<double>(r.fidelity)};
  return out;
}

}  // namespace

int main() {
  study::MpiSession session;
  if (session.size() < 2) {
    std::fprintf(stderr, "farm_check: run it under mpirun with at least 2 ranks\n");
    return 2;
  }
  if (session.rank() != 0) {
    study::wire::Hello hello;
    hello.ok = true;
    hello.slots = session.rank();
    hello.text = "farm-check";
    study::serve_farm(session, hello, handler);
    return 0;
  }

  study::FarmMaster farm(session, "farm-check");
  std::atomic<long> errors{0};
  auto fail = [&](const std::string& what) {
    if (errors.fetch_add(1) < 10) std::fprintf(stderr, "farm_check: %s\n", what.c_str());
  };
  int expected_slots = 0;
  for (int r = 1; r < session.size(); ++r) expected_slots += r;
  if (farm.slots() != expected_slots) fail("slots " + std::to_string(farm.slots()));
  if (farm.workers() != session.size() - 1) fail("workers " + std::to_string(farm.workers()));

  constexpr int kThreads = 8, kPerThread = 40;
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t)
    pool.emplace_back([&, t] {
      for (int k = 0; k < kPerThread; ++k) {
        const long i = t * kPerThread + k;
        study::EvaluationRequest r;
        if (k % 10 == 9) {  // now and then a reference design
          r.reference = static_cast<int>(i);
          const search::Outcome out = farm.evaluate(r);
          if (!out.ok || out.objectives.size() != 2 || out.objectives[0] != -static_cast<double>(i))
            fail("reference " + std::to_string(i) + " got another outcome");
          continue;
        }
        r.fidelity = static_cast<int>(i % 2);
        r.x = {static_cast<double>(i), 0.1 * t};
        const search::Outcome out = farm.evaluate(r);
        if (i % 7 == 3) {
          if (out.ok || out.reason.find("evaluation failed on rank") == std::string::npos ||
              out.reason.find("synthetic failure " + std::to_string(i)) == std::string::npos)
            fail("request " + std::to_string(i) +
                 ": no infeasible outcome with the reason: " + out.reason);
          continue;
        }
        if (!out.ok || out.objectives.size() != 2 || out.objectives[0] != 2.0 * i ||
            out.objectives[1] != 0.1 * t || out.constraints.size() != 1 ||
            out.constraints[0] != static_cast<double>(i % 2))
          fail("request " + std::to_string(i) + " got another outcome");
        if (!(out.time_s > 0)) fail("request " + std::to_string(i) + " has no evaluation time");
      }
    });
  for (auto& t : pool) t.join();
  const study::FarmStats stats = farm.stats();
  if (stats.requests != kThreads * kPerThread) fail("requests " + std::to_string(stats.requests));
  farm.stop();
  try {
    farm.evaluate(study::EvaluationRequest{0, {1.0, 0.0}, -1});
    fail("a stopped farm evaluated");
  } catch (const std::runtime_error&) {
  }
  if (errors.load() > 0) return 1;
  std::printf("farm_check: %ld requests from %d threads on %d slots: every outcome its own\n",
              stats.requests, kThreads, farm.slots());
  return 0;
}
