// Elastic solver benchmark on the real plated-defect model: a design closed and placed in the defect
// (evaluate::build_case), day-0 element properties, the elastic problem of defect::make_elastic_problem,
// exactly as `fgscaffold stress` builds it. For each element size, multigrid-PCG and Jacobi-PCG at the
// same tolerance in the same run. One JSON object per line on stdout:
//   {"element_mm":..,"preconditioner":"multigrid","free_dofs":..,"levels":..,"iterations":..,
//    "status":..,"relative_residual":..,"setup_s":..,"solve_s":..,"solver_bytes":..,"bytes_per_dof":..,
//    "solve_peak_rss_bytes":..,"rss_bytes_per_dof":..,"threads":..}
// and, per size, {"element_mm":..,"speedup_total":..,"speedup_solve":..,"speedup_cpu":..,"jacobi_converged":..}
// (Jacobi time / multigrid time, wall set-up + solve, wall solve, process CPU time of set-up + solve; a
// capped Jacobi run makes the ratio a lower bound). cpu_s is less sensitive than wall time to other jobs
// on a shared machine.
// solve_peak_rss_bytes is the process peak RSS during set-up and solve, measured from a reset of the
// high-water mark just before the solver is built, minus the RSS at that moment (so the lattice and the
// problem arrays, which belong to the caller, are not counted).
//
// Usage: bench_defect [--design designs/radial_type1.toml] [--defect designs/defects/ovine_femur_30mm.toml]
//        [--h 1.0,0.5] [--threads 2] [--tol 1e-8] [--jacobi-max 20000] [--no-jacobi] [--no-mg]
//        [--degree D] [--range R] [--coarse N] [--block F] [--block-level L] [--split F] [--wcycle | --vcycle] [--baseline] [--repeat N]
//        [--write-poro FILE]
//   --write-poro FILE: also write the day-0 poroelastic problem of the first element size (1 s ramp in two
//   steps, as the regeneration loop) and its per-element pore fraction, in the stored-model format that
//   PoroBench.DISABLED_StoredModelStudy (tests/fem/test_poro_bench.cpp) reads via FGS_PORO_PROBLEM.
// Sample (from the repository root):
//   OMP_WAIT_POLICY=passive build/bench/fem/bench_defect --h 1.0,0.5 --threads 2
#include <malloc.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "bench/fem/parse_list.hpp"
#include "bench/fem/poro_model_file.hpp"
#include "core/error.hpp"
#include "defect/fe_problem.hpp"
#include "defect/materials.hpp"
#include "evaluate/scaffold_case.hpp"
#include "evaluate/stress_analysis.hpp"
#include "fem/elastic_solver.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"

namespace {

// A field of /proc/self/status in bytes (VmRSS, VmHWM), or -1.
long proc_status_bytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(key);
  while (std::getline(in, line))
    if (line.compare(0, n, key) == 0 && line.size() > n && line[n] == ':') return std::atol(line.c_str() + n + 1) * 1024L;
  return -1;
}

// Resets the peak-RSS mark to the current RSS (Linux clear_refs); false if unsupported.
bool reset_peak_rss() {
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5";
  return bool(f.flush());
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Run {
  fgs::fem::ElasticSolution sol;
  double cpu_s = 0.0;  // process CPU time (all threads) of set-up + solve [s]
  long rss = -1;  // peak RSS above the baseline during set-up + solve [bytes], -1 if unknown
};

Run run_solver(const fgs::fem::ElasticProblem& p, const fgs::fem::SolverOptions& o) {
  Run r;
  malloc_trim(0);  // return freed memory, so that the solver's pages are counted anew
  const bool ok = reset_peak_rss();
  const long base = proc_status_bytes("VmRSS");
  const double c0 = cpu_seconds();
  r.sol = fgs::fem::solve_elastic(p, o);
  r.cpu_s = cpu_seconds() - c0;
  const long hwm = proc_status_bytes("VmHWM");
  if (ok && base >= 0 && hwm >= 0) r.rss = hwm - base;
  return r;
}

void print(double h, const char* name, const fgs::fem::SolverOptions& o, const Run& r) {
  const bool mg = o.preconditioner == fgs::fem::Preconditioner::kMultigrid;
  const auto& s = r.sol;
  std::printf(
      "{\"element_mm\":%.4g,\"preconditioner\":\"%s\",\"cycle\":\"%s\",\"degree\":%d,\"free_dofs\":%zu,\"levels\":%d,"
      "\"iterations\":%d,\"status\":\"%s\",\"relative_residual\":%.3e,\"setup_s\":%.3f,\"solve_s\":%.3f,\"cpu_s\":%.2f,"
      "\"solver_bytes\":%zu,\"bytes_per_dof\":%.1f,\"solve_peak_rss_bytes\":%ld,\"rss_bytes_per_dof\":%.1f,"
      "\"stiff_block_dofs\":%zu,\"threads\":%d}\n",
      h, name, mg ? (o.cycle == fgs::fem::Cycle::kW ? "W" : "V") : "-", mg ? o.smoother_degree : 0, s.free_dofs, s.levels, s.iterations, fgs::core::to_string(s.status),
      s.relative_residual, s.setup_s, s.solve_s, r.cpu_s, s.memory_bytes, double(s.memory_bytes) / double(s.free_dofs),
      r.rss, r.rss >= 0 ? double(r.rss) / double(s.free_dofs) : -1.0, s.stiff_block_dofs, o.threads);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace fgs;
  std::string design_path = "designs/radial_type1.toml", defect_path = "designs/defects/ovine_femur_30mm.toml";
  std::string poro_path;  // --write-poro
  std::vector<double> hs{1.0, 0.5};
  fem::SolverOptions opt;
  opt.threads = 2;
  int jacobi_max = 20000, repeat = 1;
  bool jacobi = true, mg = true, baseline = false;
  for (int i = 1; i < argc; ++i) {
    const bool has = i + 1 < argc;
    if (!std::strcmp(argv[i], "--design") && has) design_path = argv[++i];
    else if (!std::strcmp(argv[i], "--defect") && has) defect_path = argv[++i];
    else if (!std::strcmp(argv[i], "--h") && has) hs = bench::parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && has) opt.threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--tol") && has) opt.relative_tolerance = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--jacobi-max") && has) jacobi_max = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--degree") && has) opt.smoother_degree = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--range") && has) opt.smoother_range = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--coarse") && has) opt.coarse_max_dofs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--block-level") && has) opt.stiff_block_level = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--block") && has) opt.stiff_block_fraction = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--split") && has) opt.coarse_split_fraction = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeat") && has) repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--write-poro") && has) poro_path = argv[++i];
    else if (!std::strcmp(argv[i], "--no-jacobi")) jacobi = false;
    else if (!std::strcmp(argv[i], "--no-mg")) mg = false;
    else if (!std::strcmp(argv[i], "--baseline")) baseline = true;
    else if (!std::strcmp(argv[i], "--wcycle")) opt.cycle = fem::Cycle::kW;
    else if (!std::strcmp(argv[i], "--vcycle")) opt.cycle = fem::Cycle::kV;
    else {
      std::fprintf(stderr, "unknown or incomplete option %s\n", argv[i]);
      return 2;
    }
  }
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);  // fixed: large blocks always mapped and unmapped on free
  try {
    // 1. The case: closure and the defect lattice (as `fgscaffold stress`).
    const auto t0 = std::chrono::steady_clock::now();
    const geometry::Design design = io::load_design(design_path);
    const defect::DefectSpec spec = io::load_defect(defect_path);
    const evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
    if (!c.feasible) {
      std::fprintf(stderr, "design infeasible: %s\n", c.infeasible_reason.c_str());
      return 1;
    }
    std::printf("{\"design\":\"%s\",\"defect\":\"%s\",\"lattice\":[%d,%d,%d],\"case_s\":%.2f}\n", design.name.c_str(),
                spec.name.c_str(), c.model.lattice.nx, c.model.lattice.ny, c.model.lattice.nz,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    for (double h : hs) {
      // 2. The FE problem at this element size.
      const int k = int(std::lround(h / spec.mesh.lattice_mm));
      if (k < 1 || spec.mesh.grid_multiple % k != 0 || std::abs(k * spec.mesh.lattice_mm - h) > 1e-9) {
        std::fprintf(stderr, "element size %g is not lattice_mm times a divisor of grid_multiple\n", h);
        return 2;
      }
      const auto props = evaluate::day0_properties(c.model, k);
      const fem::ElasticProblem p = defect::make_elastic_problem(c.model, k, props);
      std::printf("{\"element_mm\":%.4g,\"grid\":[%d,%d,%d],\"nodes\":%zu}\n", h, p.grid.nx, p.grid.ny, p.grid.nz,
                  fem::num_nodes(p.grid));
      if (!poro_path.empty() && h == hs.front()) {
        const bench::StoredPoroModel m{
            defect::make_poroelastic_problem(c.model, k, props, 1.0, 2),
            defect::label_fraction(c.model.lattice, c.model.labels, k, std::uint8_t(core::Label::kPore))};
        if (!bench::write_poro_model(poro_path, m)) {
          std::fprintf(stderr, "%s: cannot write the poroelastic model\n", poro_path.c_str());
          return 1;
        }
        std::printf("{\"poroelastic_model\":\"%s\"}\n", poro_path.c_str());
      }
      // 3. Multigrid-PCG and Jacobi-PCG at the same tolerance.
      double mg_total = 0.0, mg_solve = 0.0, mg_cpu = 0.0;
      if (baseline) {  // the former default (V-cycle, degree 2, no stiff block, no class split) beside a variant
        fem::SolverOptions b = opt;
        b.cycle = fem::Cycle::kV, b.smoother_degree = 2, b.stiff_block_fraction = 0.0, b.coarse_split_fraction = 0.0;
        print(h, "multigrid", b, run_solver(p, b));
      }
      if (mg) {
        for (int r = 0; r < repeat; ++r) {
          const Run m = run_solver(p, opt);
          print(h, "multigrid", opt, m);
          if (r == 0 || m.sol.setup_s + m.sol.solve_s < mg_total)
            mg_total = m.sol.setup_s + m.sol.solve_s, mg_solve = m.sol.solve_s, mg_cpu = m.cpu_s;
        }
      }
      if (!jacobi) continue;
      fem::SolverOptions o = opt;
      o.preconditioner = fem::Preconditioner::kJacobi;
      o.max_iterations = jacobi_max;
      const Run jc = run_solver(p, o);
      print(h, "jacobi", o, jc);
      if (mg)
        std::printf("{\"element_mm\":%.4g,\"speedup_total\":%.2f,\"speedup_solve\":%.2f,\"speedup_cpu\":%.2f,"
                    "\"jacobi_converged\":%s}\n", h,
                    (jc.sol.setup_s + jc.sol.solve_s) / mg_total, jc.sol.solve_s / mg_solve, jc.cpu_s / mg_cpu,
                    jc.sol.status == core::SolveStatus::kConverged ? "true" : "false");
      std::fflush(stdout);
    }
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
