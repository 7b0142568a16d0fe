// Multigrid variants: V and W cycles, the fine-level stiff-body block smoother, coarse spaces split by
// stiffness class or not. Each must give a
// symmetric positive definite preconditioner (it runs inside PCG and MINRES) and the same solution.
#include <gtest/gtest.h>

#include <cmath>
#include <chrono>
#include <thread>
#include <vector>

#include "bench/fem/synthetic_model.hpp"
#include "fem/elastic_solver.hpp"
#include "fem_test_util.hpp"

namespace fgs::fem {
namespace {

using testing::norm;

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// Deterministic pseudo-random vector, 0 on eliminated dofs.
std::vector<double> random_free(const ElasticSolver& s, unsigned seed) {
  const auto& free = s.free_dofs();
  std::vector<double> v(free.size(), 0.0);
  unsigned x = seed;
  for (std::size_t i = 0; i < v.size(); ++i) {
    x = x * 1664525u + 1013904223u;
    if (free[i]) v[i] = double(x >> 8) / double(1u << 24) - 0.5;
  }
  return v;
}

ElasticProblem plated(double h) {
  synthetic::ModelOptions mo;
  mo.h = h;
  return synthetic::make_plated_bone(mo);
}

SolverOptions variant(Cycle cycle, double block, int block_level = 0, double split = 0.6) {
  SolverOptions o;
  o.relative_tolerance = 1e-10;
  o.coarse_max_dofs = 500;
  o.cycle = cycle;
  o.coarse_split_fraction = split;
  o.stiff_block_fraction = block;
  o.stiff_block_level = block_level;
  if (block_level > 0) o.stiff_block_max_share = 1.0;  // at 2 mm the plate is a large share of level 1
  return o;
}

TEST(Multigrid, EveryVariantIsSymmetricPositiveDefinite) {
  const ElasticProblem p = plated(2.0);
  for (Cycle cycle : {Cycle::kV, Cycle::kW})
    for (double block : {0.0, 0.9, 1.9, -1.0}) {  // 1.9: the block on the first coarse level; -1: no split
      const int level = block > 1.0 ? 1 : 0;
      const ElasticSolver s(p, block < 0.0 ? variant(cycle, 0.0, 0, 0.0) : variant(cycle, level ? block - 1.0 : block, level));
      ASSERT_GE(s.levels(), 3);
      EXPECT_EQ(s.stiff_block_dofs() > 0, block > 0.0);
      std::vector<double> bu, bv;
      for (unsigned seed = 1; seed <= 3; ++seed) {
        const std::vector<double> u = random_free(s, seed), v = random_free(s, 100 + seed);
        s.apply_preconditioner(u, bu);
        s.apply_preconditioner(v, bv);
        // The coarse levels compute in single precision, so the cycle is symmetric to single-precision
        // rounding (about 1e-7 relative); a genuinely non-symmetric cycle is off by order 1.
        const double vbu = dot(v, bu), ubv = dot(u, bv);
        EXPECT_NEAR(vbu, ubv, 1e-5 * std::sqrt(dot(u, bu) * dot(v, bv)))
            << "cycle " << int(cycle) << ", block " << block;
        EXPECT_GT(dot(u, bu), 0.0);
        // Eliminated dofs stay 0.
        for (std::size_t i = 0; i < bu.size(); ++i) {
          if (!s.free_dofs()[i]) {
            ASSERT_EQ(bu[i], 0.0);
          }
        }
      }
    }
}

TEST(Multigrid, VariantsAgreeAndStrongerOnesNeedFewerIterations) {
  const ElasticProblem p = plated(2.0);
  const ElasticSolution v = solve_elastic(p, variant(Cycle::kV, 0.0));
  const ElasticSolution w = solve_elastic(p, variant(Cycle::kW, 0.0));
  const ElasticSolution vb = solve_elastic(p, variant(Cycle::kV, 0.9));
  const ElasticSolution vb1 = solve_elastic(p, variant(Cycle::kV, 0.9, 1));
  const ElasticSolution unsplit = solve_elastic(p, variant(Cycle::kV, 0.0, 0, 0.0));
  for (const auto* s : {&v, &w, &vb, &vb1, &unsplit}) {
    ASSERT_EQ(s->status, core::SolveStatus::kConverged);
    EXPECT_LT(s->relative_residual, 1e-9);
    std::vector<double> d = s->displacement_mm;
    for (std::size_t i = 0; i < d.size(); ++i) d[i] -= v.displacement_mm[i];
    EXPECT_LT(norm(d), 1e-7 * norm(v.displacement_mm));
  }
  EXPECT_LT(w.iterations, v.iterations);
  // The plate and screws are the block (at 2 mm the plate is one element thick, so the gain is small;
  // bench_elastic at 1 mm: 78 -> 25 iterations).
  EXPECT_GT(vb.stiff_block_dofs, 0u);
  EXPECT_LT(vb.iterations, v.iterations);
  EXPECT_GT(vb1.stiff_block_dofs, 0u);
  EXPECT_LT(vb1.stiff_block_dofs, vb.stiff_block_dofs);
  EXPECT_LE(vb1.iterations, v.iterations);
}

// The synthetic plated bone, two levels with an exact coarse solve: the coarse space split by stiffness
// class contains the unsplit one (each unsplit coarse function is the sum of its class pieces), so the
// two-grid method cannot get worse; here it gets markedly better (21 -> 15 iterations; at 1 mm 69 -> 18,
// and the V-cycle 84 -> 34), because the unsplit coarse functions of the plate's nodes drag the tissue on
// it. With deeper hierarchies the gain depends on the model (bench/fem/README.md).
TEST(Multigrid, ClassSplitCoarseSpaceHelpsTheTwoGridMethod) {
  const ElasticProblem p = plated(2.0);
  SolverOptions o;
  o.relative_tolerance = 1e-10;
  o.coarse_split_fraction = 0.0;
  o.preconditioner = Preconditioner::kJacobi;
  o.max_iterations = 1;
  const std::size_t fine_dofs = solve_elastic(p, o).free_dofs;
  o.preconditioner = Preconditioner::kMultigrid;
  o.max_iterations = 5000;
  o.coarse_max_dofs = int(fine_dofs) - 1;  // coarsen once
  const ElasticSolution unsplit = solve_elastic(p, o);
  o.coarse_split_fraction = 0.6;
  const ElasticSolution split = solve_elastic(p, o);
  ASSERT_EQ(unsplit.status, core::SolveStatus::kConverged);
  ASSERT_EQ(split.status, core::SolveStatus::kConverged);
  EXPECT_EQ(unsplit.levels, 2);
  EXPECT_EQ(split.levels, 2);
  EXPECT_LT(5 * split.iterations, 4 * unsplit.iterations) << split.iterations << " vs " << unsplit.iterations;
  std::vector<double> d = split.displacement_mm;
  for (std::size_t i = 0; i < d.size(); ++i) d[i] -= unsplit.displacement_mm[i];
  EXPECT_LT(norm(d), 1e-7 * norm(unsplit.displacement_mm));
}

// The stored coarse operators are the Galerkin products P^T A P on every level, for the eight-node
// elements (trilinear tables) and for the larger ones where the classes meet (general path); single
// precision allows about 1e-7. Without the split every coarse element has eight nodes.
TEST(Multigrid, CoarseOperatorsAreGalerkinProducts) {
  const ElasticProblem p = plated(2.0);
  SolverOptions o = variant(Cycle::kW, 0.0);
  const ElasticSolver split(p, o);
  ASSERT_GE(split.levels(), 3);
  EXPECT_GT(split.max_coarse_element_nodes(), 8);
  EXPECT_LE(split.max_coarse_element_nodes(), 16);
  EXPECT_LT(split.galerkin_defect(), 1e-5);
  o.coarse_split_fraction = 0.0;
  const ElasticSolver unsplit(p, o);
  EXPECT_EQ(unsplit.max_coarse_element_nodes(), 8);
  EXPECT_LT(unsplit.galerkin_defect(), 1e-5);
}

TEST(Multigrid, StiffBlockIsSkippedWhenTooLarge) {
  // A homogeneous box: every element is "stiffest", so the block would be the whole problem.
  ElasticProblem p = testing::box(8, 8, 8, 1.0, 1000.0f, 0.3f);
  testing::fix_face(p, 2, 0, 7);
  testing::traction_on_max_face(p, 2, 2, 1.0);
  SolverOptions o = variant(Cycle::kV, 0.9);
  const ElasticSolver s(p, o);
  EXPECT_EQ(s.stiff_block_dofs(), 0u);
  o.stiff_block_max_share = 1.0;
  const ElasticSolver all(p, o);
  EXPECT_EQ(all.stiff_block_dofs(), all.free_dofs().size() - std::size_t(3 * 81));  // z = 0 face fixed
  const ElasticSolution sol = all.solve();
  ASSERT_EQ(sol.status, core::SolveStatus::kConverged);
  EXPECT_LE(sol.iterations, 2);  // an exact fine solve inside the V-cycle
}

// Stiff blocks held only by tissue 1e8 times softer: the single-precision rounding of the coarse
// matrices exceeds their soft eigenvalues, so the coarsest factor needs a larger diagonal shift (it
// failed, and the solve returned infeasible, with the fixed 1e-10 shift).
TEST(Multigrid, CoarsestFactorSurvivesSinglePrecisionAt1e8Contrast) {
  ElasticProblem p = testing::box(16, 16, 16, 0.5, 1e-3f, 0.3f);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i)
        if (i % 8 >= 2 && i % 8 < 6 && j % 8 >= 2 && j % 8 < 6 && k % 8 >= 2 && k % 8 < 6)
          p.youngs_MPa[std::size_t(i) + 16 * (std::size_t(j) + 16 * std::size_t(k))] = 1e5f;
  testing::fix_face(p, 2, 0, 7);
  testing::traction_on_max_face(p, 2, 2, -1e-3);
  SolverOptions o;
  o.coarse_max_dofs = 200;
  o.max_iterations = 2000;
  const ElasticSolution s = solve_elastic(p, o);
  EXPECT_EQ(s.status, core::SolveStatus::kConverged);
  EXPECT_LT(s.relative_residual, 1e-6);
}

TEST(Multigrid, OptionsValidated) {
  const ElasticProblem p = testing::box(2, 2, 2, 1.0, 1.0f, 0.3f);
  SolverOptions o;
  o.stiff_block_fraction = -0.1;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o.stiff_block_fraction = 1.5;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o = SolverOptions{};
  o.stiff_block_max_share = 0.0;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o = SolverOptions{};
  o.stiff_block_level = -1;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o = SolverOptions{};
  o.coarse_split_fraction = 1.5;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
  o.coarse_split_fraction = -0.5;
  EXPECT_THROW(ElasticSolver(p, o), core::InputError);
}

// At 1 mm (about 150 k dofs) the fine and first coarse levels are large enough to run their loops on
// two threads (smaller vectors stay serial).
TEST(Multigrid, WCycleAndBlockIndependentOfThreadCount) {
  const ElasticProblem p = plated(1.0);
  SolverOptions o = variant(Cycle::kW, 0.9, 1);
  o.threads = 1;
  const ElasticSolution a = solve_elastic(p, o);
  o.threads = 2;
  const ElasticSolution b = solve_elastic(p, o);
  ASSERT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.displacement_mm, b.displacement_mm);
}

// Work handed to apply_preconditioner runs once, on a thread of its own when the cycle has a
// single-threaded coarse level below a multi-threaded one (here: 59 k fine dofs, 2 threads), after the
// cycle otherwise; the cycle's result is the same either way.
TEST(Multigrid, WorkBesideTheCoarseLevelsRunsOnceAndChangesNothing) {
  const ElasticProblem p = testing::checker(26, 100.0f, 1.0f);
  for (const int threads : {1, 2}) {
    SolverOptions o;
    o.threads = threads;
    const ElasticSolver s(p, o);
    const std::vector<double> in = random_free(s, 7);
    std::vector<double> plain, beside;
    s.apply_preconditioner(in, plain);
    int runs = 0;
    std::thread::id where;
    s.apply_preconditioner(in, beside, [&] { ++runs, where = std::this_thread::get_id(); });
    EXPECT_EQ(runs, 1);
    EXPECT_EQ(where != std::this_thread::get_id(), threads == 2) << threads << " threads";
    EXPECT_EQ(plain, beside);
  }
}

// A first coarse level of 10 000 to 50 000 dofs runs its products on one thread while work runs beside
// it and on two once that work is done or when there is none: the cycle's output is the same to the bit
// whichever way, and at one thread.
TEST(Multigrid, CoarseProductsGiveTheSameBitsOnOneOrTwoThreads) {
  const ElasticProblem p = testing::checker(40, 100.0f, 1.0f);
  std::vector<double> reference;
  for (const int threads : {1, 2}) {
    SolverOptions o;
    o.threads = threads;
    const ElasticSolver s(p, o);
    ASSERT_GE(s.levels(), 3);
    const std::vector<double> in = random_free(s, 11);
    std::vector<double> plain, beside_slow, beside_fast;
    s.apply_preconditioner(in, plain);
    s.apply_preconditioner(in, beside_slow, [] { std::this_thread::sleep_for(std::chrono::milliseconds(40)); });
    s.apply_preconditioner(in, beside_fast, [] {});
    if (reference.empty()) reference = plain;
    EXPECT_EQ(plain, reference) << threads << " threads";
    EXPECT_EQ(beside_slow, reference) << threads << " threads";
    EXPECT_EQ(beside_fast, reference) << threads << " threads";
  }
}

}  // namespace
}  // namespace fgs::fem
