// Measurements of the poroelastic solver on a synthetic plated-defect model (not run by default:
// --gtest_also_run_disabled_tests --gtest_filter='PoroBench.*'). Size via FGS_PORO_BENCH_H (element edge,
// mm, default 0.5). Prints dofs, iterations and times; asserts only that the solves converge.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "fem/poroelastic.hpp"

namespace {

using namespace fgs;

struct Tissue {
  double E, nu, k, Kg, n;
};
// Table 1 of the paper (permeability 1e-14 m^4/Ns = 1e-2 mm^4/Ns); marrow taken as granulation-like.
constexpr Tissue kGranulation{0.2, 0.167, 0.01, 2300.0, 0.8};
constexpr Tissue kMatureBone{17000.0, 0.3, 0.37, 13940.0, 0.8};
constexpr Tissue kCortical{17000.0, 0.3, 1e-5, 13920.0, 0.05};
constexpr double kFluidK = 2300.0;

void set_tissue(fem::PoroelasticProblem& p, std::size_t e, const Tissue& t) {
  p.solid.youngs_MPa[e] = float(t.E);
  p.solid.poisson[e] = float(t.nu);
  const double kd = t.E / (3 * (1 - 2 * t.nu));
  const double alpha = std::max(0.0, 1.0 - kd / t.Kg);  // Table 1 gives K_drained > K_grain for bone
  p.biot_alpha[e] = float(alpha);
  p.storage_per_MPa[e] = float(std::max(1e-6, t.n / kFluidK + (alpha - t.n) / t.Kg));
  p.permeability_mm4_per_Ns[e] = float(t.k);
  p.porosity[e] = float(t.n);
}

void set_solid(fem::PoroelasticProblem& p, std::size_t e, double E, double nu) {
  p.solid.youngs_MPa[e] = float(E);
  p.solid.poisson[e] = float(nu);
  p.biot_alpha[e] = p.storage_per_MPa[e] = p.permeability_mm4_per_Ns[e] = p.porosity[e] = 0.0f;
}

/// Synthetic plated ovine defect: cortical tubes OD 21 / ID 15 mm, 15 mm segments each side of a 30 mm
/// defect holding a cubic strut lattice (cell 2.4 mm, 55 % solid Ti) with granulation tissue in its pores,
/// a 2 mm callus sleeve, marrow, a 316L plate on -x; distal end fixed, 1372 N axial on the proximal cortex;
/// free callus surface drained. `tissue` fills pores and callus.
fem::PoroelasticProblem defect_model(double h, const Tissue& tissue) {
  const double R = 12.5, L = 60.0;
  const int nxy = int(std::round(2 * R / h)), nz = int(std::round(L / h));
  fem::PoroelasticProblem p;
  p.solid.grid = core::Grid3{nxy, nxy, nz, h, {-R, -R, 0.0}};
  const auto& g = p.solid.grid;
  const std::size_t ne = g.size(), nn = fem::num_nodes(g);
  p.solid.youngs_MPa.assign(ne, 0.0f);
  p.solid.poisson.assign(ne, 0.3f);
  p.solid.fixed.assign(nn, 0);
  p.solid.force_N.assign(3 * nn, 0.0);
  p.permeability_mm4_per_Ns.assign(ne, 0.0f);
  p.biot_alpha.assign(ne, 0.0f);
  p.storage_per_MPa.assign(ne, 0.0f);
  p.porosity.assign(ne, 0.0f);
  p.drained.assign(nn, 0);
  std::vector<char> soft(ne, 0);
  const double a = 2.4, t = 0.5334 * a;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nxy; ++j)
      for (int i = 0; i < nxy; ++i) {
        const auto c = g.center(i, j, k);
        const double r = std::hypot(c[0], c[1]);
        const std::size_t e = g.index(i, j, k);
        const bool defect = c[2] > 15.0 && c[2] < 45.0;
        if (c[0] < -10.0 && std::abs(c[1]) < 4.0 && c[2] > 3.0 && c[2] < 57.0) {
          set_solid(p, e, 200000.0, 0.305);  // plate
        } else if (!defect && r >= 7.5 && r <= 10.5) {
          set_tissue(p, e, kCortical);
        } else if (!defect && r < 7.5) {
          set_tissue(p, e, kGranulation);  // marrow
        } else if (defect && r <= 10.5) {
          auto in_strut = [&](double x) {
            const double m = std::fmod(std::fmod(x, a) + a, a);
            return std::abs(m - 0.5 * a) < 0.5 * t;
          };
          const int hits = int(in_strut(c[0])) + int(in_strut(c[1])) + int(in_strut(c[2]));
          if (hits >= 2) {
            set_solid(p, e, 104000.0, 0.3);  // Ti-6Al-4V strut
          } else {
            set_tissue(p, e, tissue);
            soft[e] = 1;
          }
        } else if (r <= 12.5 && c[2] > 13.0 && c[2] < 47.0) {
          set_tissue(p, e, tissue);  // callus sleeve
          soft[e] = 1;
        }
      }
  // Drained: nodes of soft elements that also touch a void element or the grid boundary.
  std::vector<char> touches_soft(nn, 0), touches_void(nn, 0);
  for (int k = -1; k <= nz; ++k)
    for (int j = -1; j <= nxy; ++j)
      for (int i = -1; i <= nxy; ++i) {
        const bool inside = i >= 0 && j >= 0 && k >= 0 && i < nxy && j < nxy && k < nz;
        const std::size_t e = inside ? g.index(i, j, k) : 0;
        const bool is_void = !inside || p.solid.youngs_MPa[e] == 0.0f;
        const bool is_soft = inside && soft[e];
        for (int a2 = 0; a2 < 8; ++a2) {
          const int ii = i + (a2 & 1), jj = j + ((a2 >> 1) & 1), kk = k + ((a2 >> 2) & 1);
          if (ii < 0 || jj < 0 || kk < 0 || ii > nxy || jj > nxy || kk > nz) continue;
          const auto n = fem::node_index(g, ii, jj, kk);
          touches_soft[n] |= is_soft;
          touches_void[n] |= is_void;
        }
      }
  for (std::size_t n = 0; n < nn; ++n) p.drained[n] = touches_soft[n] && touches_void[n];
  // Distal end fixed; axial load shared by the proximal cortical nodes.
  std::vector<std::size_t> top;
  for (int j = 0; j <= nxy; ++j)
    for (int i = 0; i <= nxy; ++i) {
      p.solid.fixed[fem::node_index(g, i, j, 0)] = 0b111;
      const double x = -R + i * h, y = -R + j * h, r = std::hypot(x, y);
      if (r >= 7.6 && r <= 10.4) top.push_back(fem::node_index(g, i, j, nz));
    }
  for (auto n : top) p.solid.force_N[3 * n + 2] = -1372.0 / double(top.size());
  p.ramp_time_s = 1.0;
  p.time_steps = 4;
  return p;
}

double env_h() {
  const char* s = std::getenv("FGS_PORO_BENCH_H");
  return s ? std::atof(s) : 0.5;
}

TEST(PoroBench, DISABLED_DefectModelIterationsAndTime) {
  const double h = env_h();
  for (const Tissue& tissue : {kGranulation, kMatureBone}) {
    auto prob = defect_model(h, tissue);
    fem::PoroelasticOptions opt;
    opt.linear_solver = fem::PoroLinearSolver::kMinres;
    opt.relative_tolerance = 1e-6;
    const auto cold = fem::solve_poroelastic(prob, opt);
    for (auto& E : prob.solid.youngs_MPa)
      if (E > 0.0f && E < 20000.0f) E *= 1.05f;
    const auto warm = fem::solve_poroelastic(prob, opt, &cold);
    std::size_t ndofs = 0, np = 0;
    for (auto a : prob.biot_alpha) np += a > 0;
    fem::PoroelasticStepper st(prob, opt);
    ndofs = st.num_unknowns();
    float vmax = 0, gmax = 0, pmax = 0;
    for (std::size_t e = 0; e < prob.porosity.size(); ++e) {
      vmax = std::max(vmax, cold.fluid_velocity_mm_per_s[e]);
      gmax = std::max(gmax, cold.octahedral_shear_strain[e]);
      pmax = std::max(pmax, cold.pore_pressure_MPa[e]);
    }
    std::printf("h=%.3f tissue E=%.1f unknowns=%zu (pressure %zu): cold %d it %.2f s (res %.1e) | warm %d it %.2f s"
                " | max v %.3e mm/s, max gamma_oct %.3e, max p %.3e MPa\n",
                h, tissue.E, ndofs, np, cold.iterations, cold.wall_s, cold.relative_residual, warm.iterations,
                warm.wall_s, vmax, gmax, pmax);
    EXPECT_EQ(cold.status, core::SolveStatus::kConverged);
    EXPECT_EQ(warm.status, core::SolveStatus::kConverged);
  }
}

}  // namespace

namespace {
TEST(PoroBench, DISABLED_StepIterations) {
  const double h = env_h();
  const char* it_env = std::getenv("FGS_PORO_BENCH_IT");
  std::vector<Tissue> tissues{kGranulation, kMatureBone};
  if (std::getenv("FGS_PORO_BENCH_SOFT_ONLY")) tissues = {kGranulation};
  for (const Tissue& tissue : tissues) {
    auto prob = defect_model(h, tissue);
    fem::PoroelasticOptions opt;
    opt.linear_solver = fem::PoroLinearSolver::kMinres;
    opt.relative_tolerance = 1e-6;
    opt.max_iterations = it_env ? std::atoi(it_env) : 300;
    if (const char* c = std::getenv("FGS_PORO_BENCH_NUCAP")) opt.preconditioner_max_poisson = std::atof(c);
    if (std::getenv("FGS_PORO_BENCH_JACOBI")) opt.mechanics = fem::PoroMechanicsPreconditioner::kJacobi;
    fem::PoroelasticStepper st(prob, opt);
    for (int s = 1; s <= 4; ++s) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto status = st.step(0.25 * s, 0.25);
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("h=%.2f E=%.1f unknowns=%zu step %d: %s, %d it, res %.2e, %.2f s\n", h, tissue.E,
                  st.num_unknowns(), s, core::to_string(status), st.last_iterations(), st.last_relative_residual(), w);
      std::fflush(stdout);
    }
  }
}
}  // namespace

#include "fem/elastic_solver.hpp"
namespace {
TEST(PoroBench, DISABLED_Diagnose) {
  const double h = env_h();
  auto prob = defect_model(h, kGranulation);
  const auto el = fem::solve_elastic(prob.solid);
  std::printf("elastic MG-PCG: %d it, res %.2e, levels %d\n", el.iterations, el.relative_residual, el.levels);
  auto drained = prob;
  std::fill(drained.biot_alpha.begin(), drained.biot_alpha.end(), 0.0f);
  fem::PoroelasticOptions opt;
  opt.linear_solver = fem::PoroLinearSolver::kMinres;
  opt.relative_tolerance = 1e-6;
  opt.max_iterations = 300;
  fem::PoroelasticStepper st(drained, opt);
  st.step(1.0, 1.0);
  std::printf("uncoupled MINRES: %d it, res %.2e\n", st.last_iterations(), st.last_relative_residual());
}
}  // namespace

#include <algorithm>
namespace {
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

/// How the fluid term of the stimulus S = gamma/0.0375 + v/0.003 in the soft callus depends on the ramp
/// time and on drainage (direct solver; FGS_PORO_BENCH_H default 1.25 here).
TEST(PoroBench, DISABLED_SoftCallusRegime) {
  const char* hs = std::getenv("FGS_PORO_BENCH_H");
  const double h = hs ? std::atof(hs) : 1.25;
  // FGS_PORO_BENCH_SEALED=1 runs only the sealed case, FGS_PORO_BENCH_RAMP=<s> only that ramp time.
  const char* sealed_env = std::getenv("FGS_PORO_BENCH_SEALED");
  const char* ramp_env = std::getenv("FGS_PORO_BENCH_RAMP");
  std::vector<double> ramps{0.1, 1.0, 10.0, 100.0, 1000.0};
  if (ramp_env) ramps = {std::atof(ramp_env)};
  for (int drained = sealed_env ? 0 : 1; drained >= 0; --drained) {
    for (double ramp : ramps) {
      auto prob = defect_model(h, kGranulation);
      if (!drained) std::fill(prob.drained.begin(), prob.drained.end(), 0);
      prob.ramp_time_s = ramp;
      fem::PoroelasticOptions opt;
      opt.linear_solver = fem::PoroLinearSolver::kDirect;
      const auto sol = fem::solve_poroelastic(prob, opt);
      ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
      std::vector<double> v, gam, share, checker;
      const auto& g = prob.solid.grid;
      for (int k = 1; k + 1 < g.nz; ++k)
        for (int j = 1; j + 1 < g.ny; ++j)
          for (int i = 1; i + 1 < g.nx; ++i) {
            const auto e = g.index(i, j, k);
            if (!(prob.solid.youngs_MPa[e] == float(kGranulation.E)) || g.center(i, j, k)[2] < 15.0 ||
                g.center(i, j, k)[2] > 45.0)
              continue;  // callus and scaffold pores only (marrow excluded)
            const double ve = sol.fluid_velocity_mm_per_s[e], ge = sol.octahedral_shear_strain[e];
            v.push_back(ve);
            gam.push_back(ge);
            const double fs = ve / 0.003, ms = ge / 0.0375;
            share.push_back(fs + ms > 0 ? fs / (fs + ms) : 0.0);
          }
      std::printf("drained=%d ramp=%7.1f s: callus v p50 %.2e p95 %.2e max %.2e mm/s | gamma_oct p50 %.2e p95 %.2e |"
                  " fluid share of S p50 %.3f p95 %.3f | %.1f s\n",
                  drained, ramp, percentile(v, 0.5), percentile(v, 0.95), percentile(v, 1.0), percentile(gam, 0.5),
                  percentile(gam, 0.95), percentile(share, 0.5), percentile(share, 0.95), sol.wall_s);
      std::fflush(stdout);
    }
  }
}
}  // namespace

namespace {
/// Field error of loose MINRES tolerances against the direct solution (FGS_PORO_BENCH_H default 2.0).
TEST(PoroBench, DISABLED_LooseToleranceFieldError) {
  const char* hs = std::getenv("FGS_PORO_BENCH_H");
  const double h = hs ? std::atof(hs) : 2.0;
  auto prob = defect_model(h, kGranulation);
  fem::PoroelasticOptions d;
  d.linear_solver = fem::PoroLinearSolver::kDirect;
  const auto ref = fem::solve_poroelastic(prob, d);
  auto rel = [&](const std::vector<float>& a, const std::vector<float>& b) {
    double num = 0, den = 0;
    for (std::size_t e = 0; e < a.size(); ++e)
      if (prob.biot_alpha[e] > 0 && prob.solid.youngs_MPa[e] < 1.0f) {
        num += (a[e] - b[e]) * double(a[e] - b[e]);
        den += double(a[e]) * a[e];
      }
    return den > 0 ? std::sqrt(num / den) : 0.0;
  };
  std::printf("direct: %.2f s\n", ref.wall_s);
  for (double tol : {1e-3, 1e-4, 1e-5, 1e-6}) {
    fem::PoroelasticOptions o;
    o.linear_solver = fem::PoroLinearSolver::kMinres;
    o.relative_tolerance = tol;
    o.max_iterations = 3000;
    const auto s = fem::solve_poroelastic(prob, o);
    std::printf("tol %.0e: %d it, %.2f s, soft-tissue L2 error gamma_oct %.2e, fluid velocity %.2e\n", tol,
                s.iterations, s.wall_s, rel(ref.octahedral_shear_strain, s.octahedral_shear_strain),
                rel(ref.fluid_velocity_mm_per_s, s.fluid_velocity_mm_per_s));
  }
}
}  // namespace

#include <sstream>
#include <string>

#include "bench/fem/poro_model_file.hpp"
namespace {
// The stored model: the day-N problem is defect::make_poroelastic_problem(model, k, moving average of
// the RegenerationState history, ramp 1 s, 2 steps) with label_fraction(kPore) per element;
// `bench_defect --design D --h 1.0 --no-jacobi --write-poro FILE` writes the day-0 one (the fem tests
// cannot link the defect module). Format: bench/fem/poro_model_file.hpp.
/// Table 3 bands of S = gamma_oct / 0.0375 + v / 0.003 [mm/s] (mechanobiology.md; upper bounds inclusive):
/// resorption, mature bone, immature bone, cartilage, fibrous.
int band_of(double s) {
  if (s <= 0.01) return 0;
  if (s <= 0.53) return 1;
  if (s <= 1.0) return 2;
  if (s <= 3.0) return 3;
  return 4;
}

/// Tolerance / preconditioner study on a stored model (FGS_PORO_PROBLEM=<file>). FGS_PORO_CASES lists
/// "schur:tolerance" items (schur: local | jacobi | sparse | sparse_ic; uncoupled = sparse with alpha = 0), the first being the reference, e.g.
/// "sparse:1e-10,local:1e-6,sparse:1e-4". Prints iterations, wall time, the pore elements' band fractions
/// and the largest |S - S_ref| over pore elements. FGS_PORO_SCHUR_SCALE, FGS_PORO_NUCAP and FGS_PORO_VCYCLE=1
/// override schur_scale, preconditioner_max_poisson and the W-cycle.
TEST(PoroBench, DISABLED_StoredModelStudy) {
  const char* path = std::getenv("FGS_PORO_PROBLEM");
  if (!path) GTEST_SKIP() << "FGS_PORO_PROBLEM not set";
  bench::StoredPoroModel sp;
  ASSERT_TRUE(bench::read_poro_model(path, sp));
  const char* cases_env = std::getenv("FGS_PORO_CASES");
  std::string cases = cases_env ? cases_env : "sparse:1e-10,local:1e-6,sparse:1e-6";
  std::vector<float> s_ref;
  std::stringstream ss(cases);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    const std::string name = item.substr(0, colon);
    fem::PoroelasticOptions opt;
    opt.linear_solver = fem::PoroLinearSolver::kMinres;
    opt.schur = (name == "sparse" || name == "uncoupled") ? fem::PoroSchurApproximation::kSparse
                : name == "sparse_ic" ? fem::PoroSchurApproximation::kSparseIncomplete
                : name == "jacobi" ? fem::PoroSchurApproximation::kJacobiDiagonal
                                   : fem::PoroSchurApproximation::kLocal;
    opt.relative_tolerance = std::atof(item.substr(colon + 1).c_str());
    opt.max_iterations = 5000;
    if (const char* w = std::getenv("FGS_PORO_SCHUR_SCALE")) opt.schur_scale = std::atof(w);
    if (const char* c = std::getenv("FGS_PORO_NUCAP")) opt.preconditioner_max_poisson = std::atof(c);
    if (std::getenv("FGS_PORO_VCYCLE")) opt.multigrid.cycle = fem::Cycle::kV;
    if (const char* f = std::getenv("FGS_PORO_SPLIT")) opt.multigrid.coarse_split_fraction = std::atof(f);
    auto prob = sp.problem;
    if (name == "uncoupled") std::fill(prob.biot_alpha.begin(), prob.biot_alpha.end(), 0.0f);
    // The ramp of solve_poroelastic (cold start, load-extrapolated guesses), step by step for timings.
    fem::PoroelasticSolution sol;
    sol.status = core::SolveStatus::kConverged;
    const auto t0 = std::chrono::steady_clock::now();
    fem::PoroelasticStepper st(prob, opt);
    const double dt = prob.ramp_time_s / prob.time_steps;
    std::string steps;
    for (int k = 1; k <= prob.time_steps; ++k) {
      std::vector<double> gu = st.displacement(), gp = st.pressure();
      const double sc = k > 1 ? double(k) / double(k - 1) : 0.0;
      for (auto& v : gu) v *= sc;
      for (auto& v : gp) v *= sc;
      const auto ts = std::chrono::steady_clock::now();
      const auto status = st.step(double(k) / prob.time_steps, dt, &gu, &gp);
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
      if (status != core::SolveStatus::kConverged) sol.status = status;
      sol.iterations += st.last_iterations();
      sol.relative_residual = std::max(sol.relative_residual, st.last_relative_residual());
      char buf[64];
      std::snprintf(buf, sizeof buf, " %d it %.2f s;", st.last_iterations(), w);
      steps += buf;
    }
    st.fill_fields(sol);
    sol.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  steps:%s\n", steps.c_str());
    std::array<double, 5> bands{};
    std::vector<float> s(sol.octahedral_shear_strain.size(), 0.0f);
    double n = 0, dmax = 0, drel = 0;
    for (std::size_t e = 0; e < s.size(); ++e) {
      s[e] = float(sol.octahedral_shear_strain[e] / 0.0375 + sol.fluid_velocity_mm_per_s[e] / 0.003);
      if (sp.pore_fraction[e] > 0) {
        bands[std::size_t(band_of(s[e]))] += 1;
        n += 1;
        if (!s_ref.empty()) {
          dmax = std::max(dmax, double(std::abs(s[e] - s_ref[e])));
          drel = std::max(drel, double(std::abs(s[e] - s_ref[e])) / std::max(1e-3, double(std::abs(s_ref[e]))));
        }
      }
    }
    std::printf("%-7s tol %.0e: %s, %5d it, %7.2f s, res %.1e | bands %%: resorb %.2f mature %.2f immature %.2f"
                " cartilage %.2f fibrous %.2f | max |dS| %.2e (rel %.2e)\n",
                name.c_str(), opt.relative_tolerance, core::to_string(sol.status), sol.iterations, sol.wall_s,
                sol.relative_residual, 100 * bands[0] / n, 100 * bands[1] / n, 100 * bands[2] / n,
                100 * bands[3] / n, 100 * bands[4] / n, dmax, drel);
    std::fflush(stdout);
    if (s_ref.empty()) s_ref = s;
  }
}
}  // namespace

namespace {
/// MINRES iterations of the two pressure Schur approximations on the synthetic plated defect (granulation
/// tissue in the pores and callus, 1 s ramp in 2 steps) at a coarse resolution: the sparse
/// G^T diag(K')^-1 G block must need under a third of the local block's iterations (measured 77 against
/// 370 at 2.5 mm, 194 against 2204 at 1.5 mm).
TEST(PoroBench, SparseSchurBeatsLocalOnPlatedDefect) {
  const char* hs = std::getenv("FGS_PORO_BENCH_H");
  const double h = hs ? std::atof(hs) : 2.5;
  auto prob = defect_model(h, kGranulation);
  prob.time_steps = 2;
  fem::PoroelasticOptions local, sparse;
  local.linear_solver = sparse.linear_solver = fem::PoroLinearSolver::kMinres;
  local.relative_tolerance = sparse.relative_tolerance = 1e-6;
  local.schur = fem::PoroSchurApproximation::kLocal;
  sparse.schur = fem::PoroSchurApproximation::kSparse;
  const auto a = fem::solve_poroelastic(prob, local), b = fem::solve_poroelastic(prob, sparse);
  std::printf("[ measured ] plated defect h %.2f mm, %zu unknowns: iterations local %d (%.2f s), sparse %d (%.2f s)\n", h,
              fem::PoroelasticStepper(prob, sparse).num_unknowns(), a.iterations, a.wall_s, b.iterations, b.wall_s);
  ASSERT_EQ(a.status, core::SolveStatus::kConverged);
  ASSERT_EQ(b.status, core::SolveStatus::kConverged);
  EXPECT_LT(3 * b.iterations, a.iterations);
}
}  // namespace
