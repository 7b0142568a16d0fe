// Verification of the voxel elastic solver against exact and analytic solutions.
#include <gtest/gtest.h>

#include <cmath>

#include "bench/fem/synthetic_model.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/fields.hpp"
#include "fem/hex8.hpp"
#include "fem_test_util.hpp"

namespace fgs::fem {
namespace {

using testing::box;
using testing::fix_face;
using testing::node_xyz;
using testing::norm;
using testing::traction_on_max_face;

SolverOptions multigrid_options(int coarse_max_dofs = 300) {
  SolverOptions o;
  o.relative_tolerance = 1e-10;
  o.coarse_max_dofs = coarse_max_dofs;  // small, so that small test problems get several levels
  return o;
}

// Uniaxial traction on an odd-sized box with symmetry supports: the exact solution is the uniform
// strain e_xx = s/E, e_yy = e_zz = -nu s/E, which trilinear elements reproduce exactly.
TEST(ElasticSolver, PatchTestUniaxialTractionOddGrid) {
  const double e = 1000.0, nu = 0.3, s = 2.0;
  ElasticProblem p = box(7, 5, 9, 0.5, float(e), float(nu));
  fix_face(p, 0, 0, 1);
  fix_face(p, 1, 0, 2);
  fix_face(p, 2, 0, 4);
  traction_on_max_face(p, 0, 0, s);
  for (Preconditioner pc : {Preconditioner::kMultigrid, Preconditioner::kJacobi}) {
    SolverOptions o = multigrid_options();
    o.preconditioner = pc;
    ElasticSolver solver(p, o);
    if (pc == Preconditioner::kMultigrid) {
      EXPECT_GE(solver.levels(), 3);
    }
    const ElasticSolution sol = solver.solve();
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    double err = 0.0;
    for (std::size_t n = 0; n < num_nodes(p.grid); ++n) {
      const auto x = node_xyz(p, n);
      const double ex[3] = {s / e * x[0], -nu * s / e * x[1], -nu * s / e * x[2]};
      for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(sol.displacement_mm[3 * n + c] - ex[c]));
    }
    EXPECT_LT(err, 1e-7 * s / e * 3.5);  // 3.5 mm = largest coordinate
    const ElementFields f = element_fields(p, sol.displacement_mm);
    for (std::size_t el = 0; el < p.grid.size(); ++el) {
      EXPECT_NEAR(f.von_mises_MPa[el], s, 1e-5 * s);
      EXPECT_NEAR(f.volumetric_strain[el], (1 - 2 * nu) * s / e, 1e-5 * s / e);
    }
  }
}

// Displacement patch test: a general linear field prescribed on the boundary (by lifting: fixed
// boundary, load -K u_D) is reproduced in the interior.
TEST(ElasticSolver, PatchTestLinearFieldFromBoundaryDisplacements) {
  ElasticProblem p = box(6, 5, 7, 0.4, 17000.0f, 0.3f);
  const double g[3][3] = {{1e-3, 2e-4, -3e-4}, {-1e-4, -5e-4, 4e-4}, {6e-4, 1e-4, 2e-4}};
  std::vector<double> ud(3 * num_nodes(p.grid));
  for (std::size_t n = 0; n < num_nodes(p.grid); ++n) {
    const auto x = node_xyz(p, n);
    for (int c = 0; c < 3; ++c) ud[3 * n + c] = 0.01 * (c + 1) + g[c][0] * x[0] + g[c][1] * x[1] + g[c][2] * x[2];
  }
  for (int d = 0; d < 3; ++d) fix_face(p, d, 0, 7), fix_face(p, d, 1, 7);
  const std::vector<double> kud = apply_stiffness(p, ud);
  for (std::size_t i = 0; i < kud.size(); ++i) p.force_N[i] = -kud[i];
  const ElasticSolution sol = solve_elastic(p, multigrid_options(100));
  ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
  // w = u - u_D must vanish: compare with the size of the interior loads it would otherwise carry.
  EXPECT_LT(norm(sol.displacement_mm), 1e-9 * norm(ud));
}

// The matrix-free operator (sum factorisation, eight elements per SIMD batch) against the assembly of
// the dense element matrices of hex8.hpp: per-element E and nu, voids, and a slab whose element count
// is not a multiple of the batch width.
TEST(ElasticSolver, MatrixFreeOperatorMatchesDenseElementMatrices) {
  ElasticProblem p = box(11, 3, 4, 0.7, 1.0f, 0.3f);
  for (std::size_t e = 0; e < p.grid.size(); ++e) {
    p.youngs_MPa[e] = (e % 7 == 3) ? 0.0f : float(std::pow(10.0, double((e * 37) % 11) * 0.6 - 1.0));
    p.poisson[e] = 0.05f + 0.04f * float((e * 13) % 10);
  }
  std::vector<double> u(3 * num_nodes(p.grid));
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = std::sin(0.37 * double(i) + 0.2);
  std::vector<double> dense(u.size(), 0.0);
  for (int k = 0; k < p.grid.nz; ++k)
    for (int j = 0; j < p.grid.ny; ++j)
      for (int i = 0; i < p.grid.nx; ++i) {
        const std::size_t e = std::size_t(i) + std::size_t(p.grid.nx) * (std::size_t(j) + std::size_t(p.grid.ny) * std::size_t(k));
        if (p.youngs_MPa[e] == 0.0f) continue;
        const hex8::Matrix24 ke = hex8::stiffness(p.youngs_MPa[e], p.poisson[e], p.grid.h);
        std::size_t dof[24];
        for (int a = 0; a < 8; ++a) {
          const auto c = hex8::corner(a);
          for (int d = 0; d < 3; ++d) dof[3 * a + d] = 3 * node_index(p.grid, i + c[0], j + c[1], k + c[2]) + std::size_t(d);
        }
        for (int r = 0; r < 24; ++r)
          for (int c = 0; c < 24; ++c) dense[dof[r]] += ke(r, c) * u[dof[c]];
      }
  const std::vector<double> free = apply_stiffness(p, u);
  std::vector<double> diff = free;
  for (std::size_t i = 0; i < diff.size(); ++i) diff[i] -= dense[i];
  EXPECT_LT(norm(diff), 1e-13 * norm(dense));
}

TEST(ElasticSolver, RigidBodyModesInNullSpace) {
  ElasticProblem p = box(5, 4, 6, 0.3, 1.0f, 0.2f);
  for (std::size_t e = 0; e < p.grid.size(); ++e) p.youngs_MPa[e] = float(std::pow(10.0, double(e % 7)));
  for (std::size_t e = 0; e < p.grid.size(); e += 5) p.youngs_MPa[e] = 0.0f;  // voids too
  const std::size_t nn = num_nodes(p.grid);
  std::vector<double> v(3 * nn);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(0.7 * double(i));
  const double scale = norm(apply_stiffness(p, v)) / norm(v);
  for (int mode = 0; mode < 6; ++mode) {
    std::vector<double> r(3 * nn, 0.0);
    for (std::size_t n = 0; n < nn; ++n) {
      const auto x = node_xyz(p, n);
      if (mode < 3) {
        r[3 * n + mode] = 1.0;
      } else {
        const int a = (mode + 1) % 3, b = (mode + 2) % 3;  // rotation about axis mode-3
        r[3 * n + a] = -x[b];
        r[3 * n + b] = x[a];
      }
    }
    EXPECT_LT(norm(apply_stiffness(p, r)), 1e-12 * scale * norm(r)) << "mode " << mode;
  }
}

// Tip deflection of a clamped square cantilever (nu = 0, so the clamp adds no lateral constraint)
// against Timoshenko beam theory, delta = P L^3 / (3 E I) + P L / (kappa G A), kappa = 5/6. Fully
// integrated hex8 elements are too stiff in bending (parasitic shear) by O(h^2): with 4 and 8 elements
// through the depth we expect about 5 % and 1.5 % too small a deflection; the test asserts the error
// bound at 8 and that refinement reduces the error at least 2.5x (second-order convergence is 4x).
TEST(ElasticSolver, CantileverAgainstTimoshenko) {
  const double len = 16.0, b = 2.0, e = 1000.0, load = 0.5;
  const double inertia = b * b * b * b / 12.0, area = b * b, gmod = e / 2.0;
  const double exact = load * len * len * len / (3 * e * inertia) + load * len / (5.0 / 6.0 * gmod * area);
  double err[2];
  for (int r = 0; r < 2; ++r) {
    const int nd = 4 << r;
    const double h = b / nd;
    ElasticProblem p = box(int(len / h), nd, nd, h, float(e), 0.0f);
    fix_face(p, 0, 0, 7);
    traction_on_max_face(p, 0, 2, -load / area);
    const ElasticSolution sol = solve_elastic(p, multigrid_options(3000));
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    double tip = 0.0;
    for (int k = 0; k <= nd; ++k)
      for (int j = 0; j <= nd; ++j) tip += sol.displacement_mm[3 * node_index(p.grid, p.grid.nx, j, k) + 2];
    tip = -tip / double((nd + 1) * (nd + 1));
    err[r] = (exact - tip) / exact;
  }
  EXPECT_GT(err[0], 0.0);  // stiffer than the beam, as hex8 must be
  EXPECT_LT(std::abs(err[1]), 0.025);
  EXPECT_GT(err[0], 2.5 * std::abs(err[1]));
}

// Layered bar (nu = 0), 1e6 contrast. Series: layers across the load, compliance adds.
// Parallel: layers along the load, stiffness adds (prescribed end displacement by lifting).
TEST(ElasticSolver, LayeredBarSeriesAndParallelAt1e6Contrast) {
  const double h = 0.25, e_hi = 1e5, e_lo = 0.1;
  {  // series: 4 layers of 10 elements along z, alternating stiff/soft
    ElasticProblem p = box(6, 6, 40, h, float(e_hi), 0.0f);
    for (int k = 0; k < 40; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i)
          if ((k / 10) % 2 == 1) p.youngs_MPa[p.grid.index(i, j, k)] = float(e_lo);
    fix_face(p, 2, 0, 4);
    fix_face(p, 0, 0, 1);
    fix_face(p, 1, 0, 2);
    const double s = 1e-3;
    traction_on_max_face(p, 2, 2, s);
    const ElasticSolution sol = solve_elastic(p, multigrid_options());
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    const double exact = s * (20 * h / e_hi + 20 * h / e_lo);
    const double top = sol.displacement_mm[3 * node_index(p.grid, 3, 3, 40) + 2];
    EXPECT_NEAR(top, exact, 1e-6 * exact);
  }
  {  // parallel: 3 columns of 2 elements along x, stiff/soft/stiff, stretched by delta along z
    ElasticProblem p = box(6, 4, 24, h, float(e_hi), 0.0f);
    for (int k = 0; k < 24; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 2; i < 4; ++i) p.youngs_MPa[p.grid.index(i, j, k)] = float(e_lo);
    const double len = 24 * h, delta = 1e-3;
    std::vector<double> ud(3 * num_nodes(p.grid), 0.0);
    for (std::size_t n = 0; n < num_nodes(p.grid); ++n) ud[3 * n + 2] = delta * node_xyz(p, n)[2] / len;
    fix_face(p, 2, 0, 7);
    fix_face(p, 2, 1, 7);
    const std::vector<double> kud = apply_stiffness(p, ud);
    for (std::size_t i = 0; i < kud.size(); ++i) p.force_N[i] = -kud[i];
    const ElasticSolution sol = solve_elastic(p, multigrid_options());
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    std::vector<double> u = ud;
    for (std::size_t i = 0; i < u.size(); ++i) u[i] += sol.displacement_mm[i];
    const std::vector<double> ku = apply_stiffness(p, u);
    double reaction = 0.0;
    for (int j = 0; j <= 4; ++j)
      for (int i = 0; i <= 6; ++i) reaction += ku[3 * node_index(p.grid, i, j, 24) + 2];
    const double width = 2 * h * 4 * h;  // one column's cross-section
    const double exact = delta / len * (2 * e_hi + e_lo) * width;
    EXPECT_NEAR(reaction, exact, 1e-8 * exact);
  }
}

TEST(ElasticSolver, MultigridAndJacobiAgreeOnPlatedModel) {
  synthetic::ModelOptions mo;
  mo.h = 2.0;
  const ElasticProblem p = synthetic::make_plated_bone(mo);
  SolverOptions o = multigrid_options(500);
  const ElasticSolution mg = solve_elastic(p, o);
  o.preconditioner = Preconditioner::kJacobi;
  o.max_iterations = 20000;
  const ElasticSolution jac = solve_elastic(p, o);
  ASSERT_EQ(mg.status, core::SolveStatus::kConverged);
  ASSERT_EQ(jac.status, core::SolveStatus::kConverged);
  std::vector<double> diff = mg.displacement_mm;
  for (std::size_t i = 0; i < diff.size(); ++i) diff[i] -= jac.displacement_mm[i];
  EXPECT_LT(norm(diff), 1e-5 * norm(mg.displacement_mm));
  EXPECT_LT(mg.relative_residual, 1e-9);
  EXPECT_GT(jac.iterations, 5 * mg.iterations);
}

TEST(ElasticSolver, MultigridIterationsStayLowAt1e6Contrast) {
  // Checkerboard of stiff and soft cubes; the stiff phase percolates only through edges and corners.
  for (int n : {16, 24}) {
    const ElasticProblem p = testing::checker(n, 1e5f, 0.1f);
    SolverOptions o;
    o.coarse_max_dofs = 500;
    const ElasticSolution sol = solve_elastic(p, o);
    ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
    EXPECT_GE(sol.levels, 3);
    EXPECT_LE(sol.iterations, 35) << "n = " << n;
  }
}

// Two clamped plates separated by a one-element void gap, only one loaded: the coarse levels must not
// couple them (each coarse node gets one copy per connected piece of its support), so the unloaded
// plate stays exactly at rest and the iteration count stays near that of a single plate.
TEST(ElasticSolver, ThinVoidGapDoesNotCoupleBodies) {
  ElasticProblem p = box(40, 8, 7, 0.25, 1e5f, 0.3f);
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 40; ++i)
        if (k == 3) p.youngs_MPa[p.grid.index(i, j, k)] = 0.0f;  // the gap
  fix_face(p, 0, 0, 7);
  for (int j = 0; j <= 8; ++j)
    for (int k = 4; k <= 7; ++k) p.force_N[3 * node_index(p.grid, 40, j, k) + 2] = -0.01;
  SolverOptions o = multigrid_options(200);
  const ElasticSolution sol = solve_elastic(p, o);
  ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
  EXPECT_GE(sol.levels, 3);
  double lower = 0.0, upper = 0.0;
  for (std::size_t n = 0; n < num_nodes(p.grid); ++n) {
    const double z = node_xyz(p, n)[2];
    const double a = std::abs(sol.displacement_mm[3 * n + 2]);
    if (z < 0.76) lower = std::max(lower, a);
    if (z > 0.99) upper = std::max(upper, a);
  }
  EXPECT_LT(lower, 1e-7 * upper);
  EXPECT_LE(sol.iterations, 30);
}

TEST(ElasticSolver, WarmStartReducesIterations) {
  ElasticProblem p = testing::checker(16, 1e5f, 0.2f);
  SolverOptions o;
  o.coarse_max_dofs = 500;
  const ElasticSolution first = solve_elastic(p, o);
  ASSERT_EQ(first.status, core::SolveStatus::kConverged);
  // A small change, as between two regeneration days: some soft elements stiffen.
  for (std::size_t e = 0; e < p.grid.size(); e += 13)
    if (p.youngs_MPa[e] < 1.0f) p.youngs_MPa[e] = 0.3f;
  const ElasticSolution cold = solve_elastic(p, o);
  const ElasticSolution warm = solve_elastic(p, o, &first.displacement_mm);
  ASSERT_EQ(warm.status, core::SolveStatus::kConverged);
  EXPECT_LT(warm.iterations, cold.iterations);
  std::vector<double> diff = warm.displacement_mm;
  for (std::size_t i = 0; i < diff.size(); ++i) diff[i] -= cold.displacement_mm[i];
  EXPECT_LT(norm(diff), 1e-5 * norm(cold.displacement_mm));
}

TEST(ElasticSolver, BitwiseDeterministicAcrossThreadCounts) {
  // 29^3 nodes = 73k dofs: above the size from which the fine-level loops run in parallel.
  const ElasticProblem p = testing::checker(28, 1e5f, 0.1f);
  SolverOptions o;
  o.coarse_max_dofs = 2000;
  o.threads = 1;
  const ElasticSolution a = solve_elastic(p, o);
  o.threads = 2;
  const ElasticSolution b = solve_elastic(p, o);
  ASSERT_EQ(a.status, core::SolveStatus::kConverged);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_TRUE(a.displacement_mm == b.displacement_mm);
  o.threads = 3;
  o.max_iterations = 3;  // an odd thread count, a few iterations suffice to expose any difference
  o.relative_tolerance = 1e-15;
  const ElasticSolution c = solve_elastic(p, o);
  o.threads = 1;
  const ElasticSolution d = solve_elastic(p, o);
  EXPECT_TRUE(c.displacement_mm == d.displacement_mm);
}

TEST(ElasticSolver, VoidsAndFixedDofsEliminated) {
  ElasticProblem p = box(6, 6, 6, 1.0, 100.0f, 0.3f);
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 3; i < 6; ++i)
        if (j >= 3) p.youngs_MPa[p.grid.index(i, j, k)] = 0.0f;  // a void quarter column
  fix_face(p, 2, 0, 7);
  const std::size_t isolated = node_index(p.grid, 6, 6, 3), fixed = node_index(p.grid, 1, 1, 0);
  p.force_N[3 * isolated] = 5.0;  // on a node that touches no active element: ignored
  p.force_N[3 * fixed + 1] = 5.0;  // on a fixed dof: a reaction, ignored
  traction_on_max_face(p, 2, 0, 0.1);
  ElasticSolver solver(p, multigrid_options(50));
  const ElasticSolution sol = solver.solve();
  ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
  EXPECT_EQ(sol.displacement_mm[3 * isolated], 0.0);
  EXPECT_EQ(sol.displacement_mm[3 * fixed + 1], 0.0);
  EXPECT_EQ(solver.free_dofs()[3 * isolated], 0);
  EXPECT_GT(std::abs(sol.displacement_mm[3 * node_index(p.grid, 0, 0, 6)]), 0.0);
}

TEST(ElasticSolver, PreconditionerReusableForShiftedOperator) {
  // (K + c D0) u = f with D0 a positive diagonal, preconditioned by the V-cycle of K.
  const ElasticProblem p = testing::checker(16, 1e4f, 1.0f);
  SolverOptions o;
  o.coarse_max_dofs = 500;
  ElasticSolver solver(p, o);
  const auto& free = solver.free_dofs();
  const LinearMap op = [&](const std::vector<double>& in, std::vector<double>& out) {
    solver.apply_operator(in, out);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += free[i] ? 0.01 * in[i] : 0.0;
  };
  const LinearMap pre = [&](const std::vector<double>& in, std::vector<double>& out) {
    solver.apply_preconditioner(in, out);
  };
  std::vector<double> f(p.force_N.size());
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = free[i] ? p.force_N[i] : 0.0;
  std::vector<double> x(f.size(), 0.0);
  const PcgResult r = pcg(op, pre, f, x, 1e-8, 200);
  EXPECT_EQ(r.status, core::SolveStatus::kConverged);
  EXPECT_LT(r.iterations, 40);
  std::vector<double> res;
  op(x, res);
  for (std::size_t i = 0; i < res.size(); ++i) res[i] = f[i] - res[i];
  EXPECT_LT(norm(res), 1e-7 * norm(f));
}

TEST(ElasticSolver, RejectsBadOptionsAndProblems) {
  ElasticProblem p = box(2, 2, 2, 1.0, 1.0f, 0.3f);
  SolverOptions o;
  o.relative_tolerance = 0.0;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o = SolverOptions{};
  o.smoother_degree = 0;
  EXPECT_EQ(o.validate().key, "smoother_degree");
  p.poisson[3] = 0.5f;
  EXPECT_THROW(ElasticSolver(p, SolverOptions{}), core::InputError);
  p.poisson[3] = 0.3f;
  p.youngs_MPa.pop_back();
  EXPECT_THROW(ElasticSolver(p, SolverOptions{}), core::InputError);
}

TEST(ElasticSolver, ZeroLoadGivesZeroAndSingularModelIsReported) {
  ElasticProblem p = box(3, 3, 3, 1.0, 1.0f, 0.3f);
  fix_face(p, 2, 0, 7);
  const ElasticSolution z = solve_elastic(p);
  EXPECT_EQ(z.status, core::SolveStatus::kConverged);
  EXPECT_EQ(norm(z.displacement_mm), 0.0);
  // Nothing fixed and a net load: K is singular, the solve must not claim convergence.
  ElasticProblem q = box(4, 4, 4, 1.0, 1.0f, 0.3f);
  traction_on_max_face(q, 2, 2, 1.0);
  SolverOptions o;
  o.max_iterations = 200;
  o.coarse_max_dofs = 50;
  const ElasticSolution s = solve_elastic(q, o);
  EXPECT_NE(s.status, core::SolveStatus::kConverged);
}

}  // namespace
}  // namespace fgs::fem
