// Elastic solver benchmark on the synthetic plated-bone model (bench/fem/synthetic_model.hpp): for each
// element size, multigrid-PCG and Jacobi-PCG at the same tolerance in the same run. One JSON object per
// line on stdout:
//   {"h_mm":..,"preconditioner":"multigrid","free_dofs":..,"levels":..,"iterations":..,"status":..,
//    "relative_residual":..,"setup_s":..,"solve_s":..,"solver_bytes":..,"bytes_per_dof":..,
//    "peak_rss_bytes":..,"threads":..}
// and, per size, {"h_mm":..,"speedup_total":..,"speedup_solve":..} (Jacobi time / multigrid time).
//
// Usage: bench_elastic [--h 1.0,0.5] [--threads 2] [--tol 1e-8] [--jacobi-max 30000] [--no-jacobi]
//        [--degree 2] [--coarse 3000] [--block F] [--block-level L] [--wcycle | --vcycle] [--no-plate]
// Sample: bench_elastic --h 0.8,0.4 --threads 2
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/fem/parse_list.hpp"
#include "bench/fem/synthetic_model.hpp"
#include "core/error.hpp"
#include "fem/elastic_solver.hpp"

namespace {

long peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;  // Linux reports kB
}

void print(double h, bool plate, const char* name, const fgs::fem::ElasticSolution& s, int threads) {
  std::printf(
      "{\"h_mm\":%.4g,\"plate\":%s,\"preconditioner\":\"%s\",\"free_dofs\":%zu,\"levels\":%d,\"iterations\":%d,"
      "\"status\":\"%s\",\"relative_residual\":%.3e,\"setup_s\":%.3f,\"solve_s\":%.3f,\"solver_bytes\":%zu,"
      "\"bytes_per_dof\":%.1f,\"peak_rss_bytes\":%ld,\"stiff_block_dofs\":%zu,\"threads\":%d}\n",
      h, plate ? "true" : "false", name, s.free_dofs, s.levels, s.iterations, fgs::core::to_string(s.status), s.relative_residual, s.setup_s,
      s.solve_s, s.memory_bytes, double(s.memory_bytes) / double(s.free_dofs), peak_rss_bytes(), s.stiff_block_dofs, threads);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace fgs::fem;
  std::vector<double> hs{1.0, 0.5};
  SolverOptions opt;
  opt.threads = 2;
  int jacobi_max = 30000;
  bool jacobi = true, plate = true;
  for (int i = 1; i < argc; ++i) {
    const bool has = i + 1 < argc;
    if (!std::strcmp(argv[i], "--h") && has) hs = fgs::bench::parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && has) opt.threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--tol") && has) opt.relative_tolerance = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--jacobi-max") && has) jacobi_max = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--degree") && has) opt.smoother_degree = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--coarse") && has) opt.coarse_max_dofs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--block-level") && has) opt.stiff_block_level = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--block") && has) opt.stiff_block_fraction = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--wcycle")) opt.cycle = fgs::fem::Cycle::kW;
    else if (!std::strcmp(argv[i], "--vcycle")) opt.cycle = fgs::fem::Cycle::kV;
    else if (!std::strcmp(argv[i], "--no-jacobi")) jacobi = false;
    else if (!std::strcmp(argv[i], "--no-plate")) plate = false;
    else {
      std::fprintf(stderr, "unknown or incomplete option %s\n", argv[i]);
      return 2;
    }
  }
  try {
    for (double h : hs) {
      synthetic::ModelOptions mo;
      mo.h = h;
      mo.plate = plate;
      const ElasticProblem p = synthetic::make_plated_bone(mo);
      SolverOptions o = opt;
      const ElasticSolution mg = solve_elastic(p, o);
      print(h, plate, "multigrid", mg, o.threads);
      if (!jacobi) continue;
      o.preconditioner = Preconditioner::kJacobi;
      o.max_iterations = jacobi_max;
      const ElasticSolution jc = solve_elastic(p, o);
      print(h, plate, "jacobi", jc, o.threads);
      std::printf("{\"h_mm\":%.4g,\"speedup_total\":%.2f,\"speedup_solve\":%.2f,\"jacobi_converged\":%s}\n", h,
                  (jc.setup_s + jc.solve_s) / (mg.setup_s + mg.solve_s), jc.solve_s / mg.solve_s,
                  jc.status == fgs::core::SolveStatus::kConverged ? "true" : "false");
      std::fflush(stdout);
    }
  } catch (const fgs::core::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
