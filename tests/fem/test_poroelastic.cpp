// Verification of the Biot poroelastic solver against analytic solutions (mechanobiology.md section 5).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <omp.h>

#include "fem/poroelastic.hpp"

namespace {

using namespace fgs;
using fem::node_index;

/// Homogeneous poroelastic block of nx*ny*nz cubes of edge h.
fem::PoroelasticProblem block(int nx, int ny, int nz, double h, double E, double nu, double k, double alpha,
                              double storage, double porosity) {
  fem::PoroelasticProblem p;
  p.solid.grid = core::Grid3{nx, ny, nz, h, {0.0, 0.0, 0.0}};
  const std::size_t ne = p.solid.grid.size(), nn = fem::num_nodes(p.solid.grid);
  p.solid.youngs_MPa.assign(ne, float(E));
  p.solid.poisson.assign(ne, float(nu));
  p.solid.fixed.assign(nn, 0);
  p.solid.force_N.assign(3 * nn, 0.0);
  p.permeability_mm4_per_Ns.assign(ne, float(k));
  p.biot_alpha.assign(ne, float(alpha));
  p.storage_per_MPa.assign(ne, float(storage));
  p.porosity.assign(ne, float(porosity));
  p.drained.assign(nn, 0);
  return p;
}

// ---------------------------------------------------------------- Terzaghi
struct Terzaghi {
  static constexpr int kN = 40;
  static constexpr double kH = 4.0, kQ = 0.5;
  static constexpr double kE = 10.0, kNu = 0.25, kK = 0.01, kAlpha = 1.0, kS = 0.02;
  double lam = kE * kNu / ((1 + kNu) * (1 - 2 * kNu)), mu = kE / (2 * (1 + kNu));
  double kv = lam + 2 * mu, m_mod = 1.0 / kS;
  double p0 = kAlpha * m_mod * kQ / (kAlpha * kAlpha * m_mod + kv);
  double c = kK / (kS + kAlpha * kAlpha / kv);
  fem::PoroelasticProblem prob;
  Terzaghi() {
    const double h = kH / kN;
    prob = block(1, 1, kN, h, kE, kNu, kK, kAlpha, kS, 0.8);
    const auto& g = prob.solid.grid;
    for (int k = 0; k <= kN; ++k)
      for (int j = 0; j <= 1; ++j)
        for (int i = 0; i <= 1; ++i) {
          const auto n = node_index(g, i, j, k);
          prob.solid.fixed[n] = 0b011 | (k == 0 ? 0b100 : 0);
          if (k == kN) {
            prob.solid.force_N[3 * n + 2] = -kQ * h * h / 4.0;
            prob.drained[n] = 1;
          }
        }
  }
  static double series_p(double zeta, double T) {
    double s = 0.0;
    for (int m = 0; m < 200; ++m) {
      const double M = (2 * m + 1) * M_PI / 2;
      s += 2.0 / M * std::sin(M * zeta) * std::exp(-M * M * T);
    }
    return s;
  }
  /// p/p0 at zeta (distance from the drained top / H) by linear interpolation of element centres.
  double profile(const std::vector<double>& p, double zeta) const {
    const double z = (1.0 - zeta) * kN - 0.5;  // in element-centre units
    const int k0 = std::clamp(int(std::floor(z)), 0, kN - 2);
    const double t = z - k0;
    return ((1 - t) * p[k0] + t * p[k0 + 1]) / p0;
  }
};

TEST(PoroelasticTerzaghi, PressureProfileAndConsolidationMatchSeries) {
  Terzaghi tz;
  fem::PoroelasticOptions opt;
  opt.linear_solver = fem::PoroLinearSolver::kDirect;
  fem::PoroelasticStepper st(tz.prob, opt);
  const double tscale = Terzaghi::kH * Terzaghi::kH / tz.c;  // t = T * tscale
  const double dt0 = 1e-7 * tscale;
  ASSERT_EQ(st.step(1.0, dt0), core::SolveStatus::kConverged);
  // Undrained response at mid-depth.
  EXPECT_NEAR(st.pressure()[Terzaghi::kN / 2] / tz.p0, 1.0, 1e-6);
  const double s0 = -st.displacement()[3 * node_index(tz.prob.solid.grid, 0, 0, Terzaghi::kN) + 2];
  EXPECT_NEAR(s0, Terzaghi::kQ * Terzaghi::kH / (tz.kv + tz.m_mod), 1e-3 * s0);
  const double s_inf = Terzaghi::kQ * Terzaghi::kH / tz.kv;
  const double targets[6] = {0.01, 0.05, 0.10, 0.20, 0.50, 1.00};
  const double table[6][5] = {{0.52050, 0.92290, 0.99959, 1.00000, 1.00000},
                              {0.24817, 0.57080, 0.88615, 0.98222, 0.99687},
                              {0.17692, 0.42376, 0.73565, 0.90128, 0.94931},
                              {0.12387, 0.30208, 0.55318, 0.71623, 0.77231},
                              {0.05801, 0.14190, 0.26219, 0.34256, 0.37078},
                              {0.01689, 0.04132, 0.07635, 0.09976, 0.10798}};
  const double degree[6] = {0.11284, 0.25231, 0.35682, 0.50409, 0.76395, 0.93126};
  const double zetas[5] = {0.10, 0.25, 0.50, 0.75, 1.00};
  double T = dt0 / tscale, worst_p = 0.0, worst_u = 0.0;
  for (int q = 0; q < 6; ++q) {
    // Backward Euler with steps of at most 1 % of the target time.
    const double dT = targets[q] * 0.01;
    while (T < targets[q] - 1e-12) {
      const double step = std::min(dT, targets[q] - T);
      ASSERT_EQ(st.step(1.0, step * tscale), core::SolveStatus::kConverged);
      T += step;
    }
    for (int z = 0; z < 5; ++z) {
      EXPECT_NEAR(Terzaghi::series_p(zetas[z], T), table[q][z], 2e-5) << "series check";
      const double got = tz.profile(st.pressure(), zetas[z]);
      EXPECT_NEAR(got, table[q][z], 0.03 * std::max(table[q][z], 0.1)) << "T=" << T << " zeta=" << zetas[z];
      worst_p = std::max(worst_p, std::abs(got - table[q][z]));
    }
    const double s = -st.displacement()[3 * node_index(tz.prob.solid.grid, 0, 0, Terzaghi::kN) + 2];
    const double U = (s - s0) / (s_inf - s0);
    EXPECT_NEAR(U, degree[q], 0.03 * degree[q]) << "T=" << T;
    worst_u = std::max(worst_u, std::abs(U - degree[q]) / degree[q]);
  }
  std::printf("[ measured ] Terzaghi: max |p/p0 - series| %.4f, max relative error of U %.4f\n", worst_p, worst_u);
}

// Largest |a - b| over the elements, relative to the load's initial pressure p0.
double max_pressure_difference(const std::vector<double>& a, const std::vector<double>& b, double p0) {
  double worst = 0.0;
  for (std::size_t e = 0; e < a.size(); ++e) worst = std::max(worst, std::abs(a[e] - b[e]) / p0);
  return worst;
}

// The regeneration loop ramps its load over 1 s in a few steps and reads the stimulus at the end,
// so the time discretisation's error is part of the stimulus. On a Terzaghi column ramped over a
// fifth of its consolidation time, the end-of-ramp pressure converges at first order with backward
// Euler and at second order with BDF2 (against a 2048-step BDF2 run).
TEST(PoroelasticTimeScheme, Bdf2ConvergesAtSecondOrderOnARampedColumn) {
  Terzaghi tz;
  const double ramp_s = 0.2 * Terzaghi::kH * Terzaghi::kH / tz.c;
  auto end_of_ramp = [&](fem::PoroTimeScheme scheme, int steps) {
    fem::PoroelasticOptions opt;
    opt.linear_solver = fem::PoroLinearSolver::kDirect;
    opt.time_scheme = scheme;
    fem::PoroelasticStepper st(tz.prob, opt);
    for (int s = 1; s <= steps; ++s)
      EXPECT_EQ(st.step(double(s) / steps, ramp_s / steps), core::SolveStatus::kConverged);
    return st.pressure();
  };
  const auto reference = end_of_ramp(fem::PoroTimeScheme::kBdf2, 2048);
  auto error = [&](fem::PoroTimeScheme scheme, int steps) {
    return max_pressure_difference(end_of_ramp(scheme, steps), reference, tz.p0);
  };
  using fem::PoroTimeScheme;
  const double be4 = error(PoroTimeScheme::kBackwardEuler, 4), be8 = error(PoroTimeScheme::kBackwardEuler, 8),
               be16 = error(PoroTimeScheme::kBackwardEuler, 16);
  const double bdf4 = error(PoroTimeScheme::kBdf2, 4), bdf8 = error(PoroTimeScheme::kBdf2, 8),
               bdf16 = error(PoroTimeScheme::kBdf2, 16);
  std::printf("[ measured ] end-of-ramp max |dp|/p0 at 4 / 8 / 16 steps: backward Euler %.2e %.2e %.2e, "
              "BDF2 %.2e %.2e %.2e\n", be4, be8, be16, bdf4, bdf8, bdf16);
  // Observed orders log2(e(n) / e(2n)).
  EXPECT_NEAR(std::log2(be8 / be16), 1.0, 0.2);
  EXPECT_GT(std::log2(bdf8 / bdf16), 1.8);
  EXPECT_LT(bdf4, 0.5 * be4);
}

// The loop's path: PoroelasticSequence grades BDF2's ramp steps so that all share the first step's
// matrix. Still second order, and one preconditioner build per problem, as with backward Euler.
TEST(PoroelasticTimeScheme, GradedBdf2RampIsSecondOrderWithOneMatrix) {
  Terzaghi tz;
  auto problem = tz.prob;
  problem.ramp_time_s = 0.2 * Terzaghi::kH * Terzaghi::kH / tz.c;
  const auto ends = fem::ramp_step_ends(4, fem::PoroTimeScheme::kBdf2);
  ASSERT_EQ(ends.size(), 5u);
  EXPECT_EQ(ends.front(), 0.0);
  EXPECT_EQ(ends.back(), 1.0);
  for (std::size_t k = 1; k < ends.size(); ++k) EXPECT_GT(ends[k], ends[k - 1]);
  const auto equal = fem::ramp_step_ends(4, fem::PoroTimeScheme::kBackwardEuler);
  for (std::size_t k = 0; k < equal.size(); ++k) EXPECT_DOUBLE_EQ(equal[k], 0.25 * double(k));
  auto end_of_ramp = [&](fem::PoroTimeScheme scheme, int steps, fem::PoroLinearSolver solver, int* builds) {
    fem::PoroelasticOptions opt;
    opt.linear_solver = solver;
    opt.relative_tolerance = 1e-12;
    opt.time_scheme = scheme;
    problem.time_steps = steps;
    fem::PoroelasticSequence seq(opt);
    const auto sol = seq.solve(problem);
    EXPECT_EQ(sol.status, core::SolveStatus::kConverged);
    if (builds) *builds = seq.stats().preconditioner_builds;
    return sol.pressure_MPa;
  };
  using fem::PoroLinearSolver;
  using fem::PoroTimeScheme;
  const auto reference = end_of_ramp(PoroTimeScheme::kBdf2, 2048, PoroLinearSolver::kDirect, nullptr);
  auto error = [&](PoroTimeScheme scheme, int steps) {
    return max_pressure_difference(end_of_ramp(scheme, steps, PoroLinearSolver::kDirect, nullptr), reference, tz.p0);
  };
  const double be2 = error(PoroTimeScheme::kBackwardEuler, 2), bdf2 = error(PoroTimeScheme::kBdf2, 2);
  const double bdf8 = error(PoroTimeScheme::kBdf2, 8), bdf16 = error(PoroTimeScheme::kBdf2, 16);
  std::printf("[ measured ] graded BDF2 end-of-ramp max |dp|/p0 at 2 / 8 / 16 steps %.2e %.2e %.2e; "
              "backward Euler at 2 steps %.2e\n", bdf2, bdf8, bdf16, be2);
  EXPECT_GT(std::log2(bdf8 / bdf16), 1.8);
  EXPECT_LT(bdf2, be2);  // measured: 0.51 of its error at 2 steps
  int builds_bdf2 = 0, builds_be = 0;
  end_of_ramp(PoroTimeScheme::kBdf2, 4, PoroLinearSolver::kMinres, &builds_bdf2);
  end_of_ramp(PoroTimeScheme::kBackwardEuler, 4, PoroLinearSolver::kMinres, &builds_be);
  EXPECT_EQ(builds_be, 1);
  EXPECT_EQ(builds_bdf2, 1);
}

TEST(PoroelasticDrainage, DrainedFaceHoldsZeroPressure) {
  Terzaghi tz;
  fem::PoroelasticOptions opt;
  opt.linear_solver = fem::PoroLinearSolver::kDirect;
  fem::PoroelasticStepper st(tz.prob, opt);
  const double tscale = Terzaghi::kH * Terzaghi::kH / tz.c;
  st.step(1.0, 1e-7 * tscale);
  for (int s = 0; s < 50; ++s) st.step(1.0, 0.002 * tscale);  // T = 0.1
  const auto& p = st.pressure();
  const int n = Terzaghi::kN;
  // Quadratic extrapolation of the top three element centres to the drained face.
  const double face = (15.0 * p[n - 1] - 10.0 * p[n - 2] + 3.0 * p[n - 3]) / 8.0;
  EXPECT_LT(std::abs(face) / tz.p0, 0.01);
  for (double v : p) EXPECT_GE(v, 0.0);
  // Without drainage the pressure stays at its undrained value.
  auto sealed = tz.prob;
  std::fill(sealed.drained.begin(), sealed.drained.end(), 0);
  fem::PoroelasticStepper st2(sealed, opt);
  st2.step(1.0, 1e-7 * tscale);
  for (int s = 0; s < 5; ++s) st2.step(1.0, 0.02 * tscale);
  for (double v : st2.pressure()) EXPECT_NEAR(v / tz.p0, 1.0, 1e-6);
}

// ---------------------------------------------------------------- Mandel
TEST(PoroelasticMandel, CryerOvershootAndCentrePressure) {
  // Plane strain, nu = 0.2, nu_u = 0.3726, incompressible grains (alpha = 1): quarter model,
  // x in [0, a] drained at x = a, z in [0, b] with a rigid frictionless platen at z = b.
  const double G = 1.0, nu = 0.2, nu_u = 0.3726, kperm = 0.1;
  const double E = 2 * G * (1 + nu), K = E / (3 * (1 - 2 * nu));
  const double Ku = 2 * G * (1 + nu_u) / (3 * (1 - 2 * nu_u));
  const double M = Ku - K, B = M / Ku;
  const int nx = 24, nz = 8;
  const double a = 1.0, h = a / nx;
  auto prob = block(nx, 1, nz, h, E, nu, kperm, 1.0, 1.0 / M, 0.5);
  const auto& g = prob.solid.grid;
  const double sigma0 = 1.0;  // mean platen stress
  std::vector<std::size_t> top;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= nx; ++i) {
        const auto n = node_index(g, i, j, k);
        std::uint8_t f = 0b010;  // plane strain
        if (i == 0) f |= 0b001;
        if (k == 0) f |= 0b100;
        prob.solid.fixed[n] = f;
        if (i == nx) prob.drained[n] = 1;
        if (k == nz) top.push_back(3 * n + 2);
      }
  prob.solid.force_N[top[0]] = -sigma0 * a * h;  // the tie group carries the whole platen force
  fem::PoroelasticOptions opt;
  opt.linear_solver = fem::PoroLinearSolver::kDirect;
  fem::PoroelasticStepper st(prob, opt, {top});
  const double lam = K - 2.0 * G / 3.0;
  const double c = kperm / (1.0 / M + 1.0 / (lam + 2 * G));
  const double tscale = a * a / c;
  const double p0 = B * (1 + nu_u) * sigma0 / 3.0;
  // Series roots of tan x = (1 - nu) / (nu_u - nu) x.
  const double C = (1 - nu) / (nu_u - nu);
  std::vector<double> roots;
  for (int n = 0; n < 60; ++n) {
    double lo = n * M_PI + 1e-9, hi = n * M_PI + M_PI / 2 - 1e-9;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((std::tan(mid) - C * mid) > 0 ? hi : lo) = mid;
    }
    roots.push_back(0.5 * (lo + hi));
  }
  auto series = [&](double x, double T) {
    double s = 0.0;
    for (double r : roots)
      s += std::sin(r) / (r - std::sin(r) * std::cos(r)) * (std::cos(r * x / a) - std::cos(r)) * std::exp(-r * r * T);
    return 2.0 * s;  // p / p0
  };
  auto centre = [&] {  // mean over the column of elements next to x = 0 (centre at x = h/2)
    double s = 0.0;
    for (int k = 0; k < nz; ++k) s += st.pressure()[g.index(0, 0, k)];
    return s / nz / p0;
  };
  const double dT0 = 1e-7;
  st.step(1.0, dT0 * tscale);
  EXPECT_NEAR(centre(), 1.0, 0.01) << "undrained Skempton pressure under the platen";
  double T = dT0, peak = 0.0, peak_T = 0.0, worst = 0.0;
  const double dT = 0.001;
  while (T < 0.4) {
    ASSERT_EQ(st.step(1.0, dT * tscale), core::SolveStatus::kConverged);
    T += dT;
    const double pc = centre();
    if (pc > peak) {
      peak = pc;
      peak_T = T;
    }
    const double ref = series(0.5 * h, T);
    if (ref > 0.3) worst = std::max(worst, std::abs(pc - ref) / ref);
  }
  std::printf("[ measured ] Mandel: centre peak %.4f at cT/a^2 %.3f, worst relative error %.4f\n", peak, peak_T,
              worst);
  EXPECT_GT(peak, 1.03) << "Mandel-Cryer overshoot";
  EXPECT_NEAR(peak, 1.0547, 0.05 * 1.0547);
  EXPECT_NEAR(peak_T, 0.058, 0.02);
  EXPECT_LT(worst, 0.05) << "centre pressure vs series while p > 0.3 p0";
}

// ---------------------------------------------------------------- undrained limit
TEST(PoroelasticUndrained, InstantaneousLoadGivesSkemptonPressure) {
  // Immature-bone-like and granulation-like skeletons with constituent moduli of Table 1:
  // unconfined uniaxial compression q, no drainage: p = B q / 3.
  struct Case { double E, nu, Kg; };
  for (const Case cs : {Case{1000.0, 0.3, 13940.0}, Case{0.2, 0.167, 2300.0}}) {
    const double Kf = 2300.0, n = 0.8, q = 0.05;
    const double Kd = cs.E / (3 * (1 - 2 * cs.nu));
    const double alpha = 1.0 - Kd / cs.Kg;
    const double storage = n / Kf + (alpha - n) / cs.Kg;
    const double B = alpha / (storage * Kd + alpha * alpha);
    const int N = 4;
    const double h = 0.5;
    auto prob = block(N, N, N, h, cs.E, cs.nu, 0.01, alpha, storage, n);
    const auto& g = prob.solid.grid;
    for (int k = 0; k <= N; ++k)
      for (int j = 0; j <= N; ++j)
        for (int i = 0; i <= N; ++i) {
          const auto nd = node_index(g, i, j, k);
          prob.solid.fixed[nd] = (i == 0 ? 1 : 0) | (j == 0 ? 2 : 0) | (k == 0 ? 4 : 0);
          if (k == N) {
            const double wx = (i == 0 || i == N) ? 0.5 : 1.0, wy = (j == 0 || j == N) ? 0.5 : 1.0;
            prob.solid.force_N[3 * nd + 2] = -q * h * h * wx * wy;
          }
        }
    prob.ramp_time_s = 1.0;
    prob.time_steps = 4;
    fem::PoroelasticOptions opt;
    const auto sol = fem::solve_poroelastic(prob, opt);
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    for (std::size_t e = 0; e < g.size(); ++e) {
      EXPECT_NEAR(sol.pore_pressure_MPa[e], B * q / 3.0, 1e-4 * B * q) << "E=" << cs.E;
      EXPECT_NEAR(sol.fluid_velocity_mm_per_s[e], 0.0, 1e-9);
    }
    // Effective stress carries the rest: von Mises of a uniaxial state equals q.
    EXPECT_NEAR(sol.von_mises_MPa[0], q, 1e-4 * q);
  }
}

// ---------------------------------------------------------------- options and solver paths
/// Element e becomes a stiff, impermeable solid (titanium-like, no fluid phase).
void make_stiff_solid(fem::PoroelasticProblem& prob, std::size_t e) {
  prob.solid.youngs_MPa[e] = 1.0e5f;
  prob.solid.poisson[e] = 0.3f;
  prob.permeability_mm4_per_Ns[e] = 0.0f;
  prob.biot_alpha[e] = 0.0f;
  prob.storage_per_MPa[e] = 0.0f;
  prob.porosity[e] = 0.0f;
}

/// An n^3-element cube: bottom nodes fixed, top nodes drained and loaded by (fx, 0, fz) N each over a
/// 1 s ramp.
void fix_bottom_drain_and_load_top(fem::PoroelasticProblem& prob, int n, double fz, double fx) {
  const auto& g = prob.solid.grid;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      prob.solid.fixed[node_index(g, i, j, 0)] = 0b111;
      const auto top = node_index(g, i, j, n);
      prob.drained[top] = 1;
      prob.solid.force_N[3 * top + 2] = fz;
      prob.solid.force_N[3 * top + 0] = fx;
    }
  prob.ramp_time_s = 1.0;
}

/// A soft, nearly undrained callus cube in a stiff frame, drained on its top face, loaded on top.
fem::PoroelasticProblem soft_in_stiff(int n, double soft_E) {
  const double h = 0.25;
  auto prob = block(n, n, n, h, soft_E, 0.167, 0.01, 1.0, 1.0 / 2300.0, 0.8);
  const auto& g = prob.solid.grid;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const bool frame = i < 2 || j < 2 || i >= n - 2 || j >= n - 2;
        if (!frame) continue;
        make_stiff_solid(prob, g.index(i, j, k));
      }
  fix_bottom_drain_and_load_top(prob, n, -0.02, 0.005);
  prob.time_steps = 4;
  return prob;
}

TEST(PoroelasticOptions, SeepageIsDarcyOverPorosity) {
  auto prob = soft_in_stiff(8, 0.2);
  for (std::size_t e = 0; e < prob.porosity.size(); ++e)
    if (prob.biot_alpha[e] > 0) prob.porosity[e] = 0.5f + 0.04f * float(e % 10);
  fem::PoroelasticOptions darcy, seep;
  seep.velocity = fem::FluidVelocity::kSeepage;
  const auto a = fem::solve_poroelastic(prob, darcy), b = fem::solve_poroelastic(prob, seep);
  ASSERT_EQ(a.status, core::SolveStatus::kConverged);
  double vmax = 0.0;
  for (std::size_t e = 0; e < prob.porosity.size(); ++e) {
    if (prob.biot_alpha[e] == 0) {
      EXPECT_EQ(a.fluid_velocity_mm_per_s[e], 0.0f);
      continue;
    }
    EXPECT_NEAR(b.fluid_velocity_mm_per_s[e], a.fluid_velocity_mm_per_s[e] / prob.porosity[e],
                1e-5 * b.fluid_velocity_mm_per_s[e] + 1e-30);
    vmax = std::max(vmax, double(a.fluid_velocity_mm_per_s[e]));
  }
  EXPECT_GT(vmax, 0.0);
}

TEST(PoroelasticOptions, EngineeringShearIsLargerAndInvalidOptionsThrow) {
  auto prob = soft_in_stiff(6, 2.0);
  fem::PoroelasticOptions t, eng;
  eng.strain = fem::ShearStrainDefinition::kEngineering;
  const auto a = fem::solve_poroelastic(prob, t), b = fem::solve_poroelastic(prob, eng);
  bool larger = false;
  for (std::size_t e = 0; e < a.octahedral_shear_strain.size(); ++e) {
    EXPECT_GE(b.octahedral_shear_strain[e], a.octahedral_shear_strain[e] * (1 - 1e-6f));
    larger |= b.octahedral_shear_strain[e] > 1.01f * a.octahedral_shear_strain[e];
  }
  EXPECT_TRUE(larger);
  fem::PoroelasticOptions bad;
  bad.relative_tolerance = 0.0;
  EXPECT_EQ(bad.validate().key, "relative_tolerance");
  bad = {};
  bad.max_iterations = 0;
  EXPECT_THROW(fem::solve_poroelastic(prob, bad), core::InputError);
  auto broken = prob;
  broken.porosity.pop_back();
  EXPECT_EQ(fem::solve_poroelastic(broken, t).status, core::SolveStatus::kInfeasible);
}

TEST(PoroelasticSolver, MinresMatchesDirectInTheSoftCallusRegime) {
  auto prob = soft_in_stiff(10, 0.2);  // contrast 5e5, nearly undrained callus
  fem::PoroelasticOptions direct, it;
  direct.linear_solver = fem::PoroLinearSolver::kDirect;
  it.linear_solver = fem::PoroLinearSolver::kMinres;
  it.relative_tolerance = 1e-10;
  const auto a = fem::solve_poroelastic(prob, direct), b = fem::solve_poroelastic(prob, it);
  ASSERT_EQ(a.status, core::SolveStatus::kConverged);
  ASSERT_EQ(b.status, core::SolveStatus::kConverged);
  EXPECT_GT(b.iterations, 0);
  double umax = 0.0, du = 0.0, pmax = 0.0, dp = 0.0;
  for (std::size_t i = 0; i < a.displacement_mm.size(); ++i) {
    umax = std::max(umax, std::abs(a.displacement_mm[i]));
    du = std::max(du, std::abs(a.displacement_mm[i] - b.displacement_mm[i]));
  }
  for (std::size_t i = 0; i < a.pressure_MPa.size(); ++i) {
    pmax = std::max(pmax, std::abs(a.pressure_MPa[i]));
    dp = std::max(dp, std::abs(a.pressure_MPa[i] - b.pressure_MPa[i]));
  }
  std::printf("[ measured ] MINRES (multigrid block) %d iterations over 4 steps, %zu elements\n", b.iterations,
              prob.porosity.size());
  EXPECT_LT(du, 1e-5 * umax);
  EXPECT_LT(dp, 1e-5 * pmax);
}

TEST(PoroelasticSolver, WarmStartReducesIterations) {
  auto prob = soft_in_stiff(10, 2.0);
  fem::PoroelasticOptions it;
  it.linear_solver = fem::PoroLinearSolver::kMinres;
  const auto first = fem::solve_poroelastic(prob, it);
  ASSERT_EQ(first.status, core::SolveStatus::kConverged);
  for (auto& E : prob.solid.youngs_MPa)
    if (E < 10.0f) E *= 1.02f;  // a few days of tissue change
  const auto cold = fem::solve_poroelastic(prob, it);
  const auto warm = fem::solve_poroelastic(prob, it, &first);
  ASSERT_EQ(cold.status, core::SolveStatus::kConverged);
  ASSERT_EQ(warm.status, core::SolveStatus::kConverged);
  std::printf("[ measured ] iterations cold %d, warm %d\n", cold.iterations, warm.iterations);
  EXPECT_LT(warm.iterations, cold.iterations);
}

TEST(PoroelasticSolver, ResultIndependentOfThreadCount) {
  auto prob = soft_in_stiff(6, 0.2);
  fem::PoroelasticOptions it;
  it.linear_solver = fem::PoroLinearSolver::kMinres;
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = fem::solve_poroelastic(prob, it);
  omp_set_num_threads(2);
  const auto two = fem::solve_poroelastic(prob, it);
  omp_set_num_threads(before);
  ASSERT_EQ(one.status, core::SolveStatus::kConverged);
  EXPECT_EQ(one.iterations, two.iterations);
  EXPECT_EQ(one.displacement_mm, two.displacement_mm);
  EXPECT_EQ(one.pressure_MPa, two.pressure_MPa);
  EXPECT_EQ(one.fluid_velocity_mm_per_s, two.fluid_velocity_mm_per_s);
}

}  // namespace

namespace {
/// Soft, nearly undrained granulation-like tissue in the cubic pores (2 x 2 x 2 elements) of a stiff
/// titanium-like lattice (1-element struts), drained only at the top: the pressure modes confined by
/// the struts make the pressure Schur complement nearly A = S + dt H there.
fem::PoroelasticProblem confined_lattice(int cells) {
  const int n = 3 * cells + 1;
  const double h = 0.4;
  auto prob = block(n, n, n, h, 0.2, 0.167, 0.01, 1.0, 1.0 / 2300.0, 0.8);
  const auto& g = prob.solid.grid;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int walls = int(i % 3 == 0) + int(j % 3 == 0) + int(k % 3 == 0);
        if (walls < 1) continue;  // closed walls: every pore is sealed by the lattice
        make_stiff_solid(prob, g.index(i, j, k));
      }
  fix_bottom_drain_and_load_top(prob, n, -0.05, 0.01);
  prob.time_steps = 2;
  return prob;
}
}  // namespace

TEST(PoroelasticSolver, SparseSchurMinresMatchesDirectInSealedPores) {
  const auto prob = confined_lattice(3);
  fem::PoroelasticOptions sparse, direct;
  sparse.linear_solver = fem::PoroLinearSolver::kMinres;
  sparse.relative_tolerance = 1e-9;
  sparse.schur = fem::PoroSchurApproximation::kSparse;
  direct.linear_solver = fem::PoroLinearSolver::kDirect;
  const auto b = fem::solve_poroelastic(prob, sparse), d = fem::solve_poroelastic(prob, direct);
  ASSERT_EQ(b.status, core::SolveStatus::kConverged);
  ASSERT_EQ(d.status, core::SolveStatus::kConverged);
  EXPECT_GT(b.iterations, 0);
  double pmax = 0.0, dp = 0.0, umax = 0.0, du = 0.0;
  for (std::size_t i = 0; i < d.pressure_MPa.size(); ++i) {
    pmax = std::max(pmax, std::abs(d.pressure_MPa[i]));
    dp = std::max(dp, std::abs(d.pressure_MPa[i] - b.pressure_MPa[i]));
  }
  for (std::size_t i = 0; i < d.displacement_mm.size(); ++i) {
    umax = std::max(umax, std::abs(d.displacement_mm[i]));
    du = std::max(du, std::abs(d.displacement_mm[i] - b.displacement_mm[i]));
  }
  EXPECT_GT(pmax, 0.0);
  EXPECT_LT(dp, 1e-5 * pmax);
  EXPECT_LT(du, 1e-5 * umax);
}

// The preconditioner's pressure block, assembled from the element stencils, is Eigen's general sparse
// product and sum to the bit (pattern and values), also with void elements, struts, fixed and drained
// nodes, spatially varying fluid properties and tied dofs (two nodes of one element sharing a dof).
TEST(PoroelasticSolver, StencilSchurAssemblyIsTheGeneralProductToTheBit) {
  const auto base = confined_lattice(2);
  auto prob = base;
  const auto& g = prob.solid.grid;
  for (std::size_t e = 0; e < g.size(); ++e) {
    if (prob.biot_alpha[e] == 0.0f) continue;
    prob.permeability_mm4_per_Ns[e] = float(0.01 * (1.0 + double(e % 7)));
    prob.biot_alpha[e] = float(0.6 + 0.05 * double(e % 5));
    prob.solid.youngs_MPa[e] = float(0.2 * (1.0 + double(e % 11)));
  }
  for (int i = 0; i < g.nx; ++i) prob.solid.youngs_MPa[g.index(i, 1, 3)] = 0.0f;  // a void row
  // Tie the x components of two nodes of pore element (1, 1, 1).
  const std::size_t a = node_index(g, 1, 1, 2), b = node_index(g, 2, 1, 2);
  const std::vector<std::vector<std::size_t>> ties = {{3 * a, 3 * b}};
  for (const double dt : {0.5, 0.05}) {
    const fem::PoroelasticStepper stepper(prob, fem::PoroelasticOptions{}, ties);
    const auto stencil = stepper.sparse_schur_matrix(dt, false), general = stepper.sparse_schur_matrix(dt, true);
    ASSERT_GT(general.value.size(), general.outer.size());
    EXPECT_EQ(stencil.outer, general.outer);
    EXPECT_EQ(stencil.inner, general.inner);
    ASSERT_EQ(stencil.value.size(), general.value.size());
    std::size_t differ = 0;
    for (std::size_t k = 0; k < general.value.size(); ++k)
      differ += std::memcmp(&stencil.value[k], &general.value[k], sizeof(double)) != 0;
    EXPECT_EQ(differ, 0u) << "dt " << dt;
  }
}
