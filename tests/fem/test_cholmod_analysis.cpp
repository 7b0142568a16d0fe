// CHOLMOD analyses in several threads at once give the same ordering as one alone (the METIS that
// CHOLMOD tries on 3-D patterns keeps process-wide random state; fem/cholmod_analysis.hpp).
#include <gtest/gtest.h>

#include <Eigen/Sparse>

#include <cstring>
#include <thread>
#include <vector>

#include "fem/cholmod_analysis.hpp"

namespace {

using Factor = Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower>;

/// The 7-point Laplacian of an n^3 grid plus a small varying diagonal (symmetric positive definite).
Eigen::SparseMatrix<double> grid_laplacian(int n) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j, int k) { return (k * n + j) * n + i; };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int r = id(i, j, k);
        double d = 0.01 + 0.001 * (r % 13);
        const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
        for (const auto& q : nb)
          if (q[0] >= 0 && q[0] < n && q[1] >= 0 && q[1] < n && q[2] >= 0 && q[2] < n) {
            t.emplace_back(r, id(q[0], q[1], q[2]), -1.0);
            d += 1.0;
          }
        t.emplace_back(r, r, d);
      }
  Eigen::SparseMatrix<double> m(n * n * n, n * n * n);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

struct Outcome {
  int ordering = -1;
  double factor_entries = 0.0;
  Eigen::VectorXd x;
};

Outcome analyse_factor_solve(const Eigen::SparseMatrix<double>& m, const Eigen::VectorXd& b) {
  Factor f;
  f.setMode(Eigen::CholmodSupernodalLLt);
  fgs::fem::analyse_pattern(f, m);
  f.factorize(m);
  Outcome o;
  const auto& c = f.cholmod();
  o.ordering = c.method[c.selected].ordering;
  o.factor_entries = c.method[c.selected].lnz;
  o.x = f.solve(b);
  return o;
}

TEST(CholmodAnalysis, ConcurrentAnalysesGiveTheOrderingOfOneAlone) {
  const auto m = grid_laplacian(24);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(m.rows(), 1.0, 2.0);
  const Outcome alone = analyse_factor_solve(m, b);
  // The race needs CHOLMOD to choose METIS here; if a CHOLMOD release stops doing so, this test no
  // longer covers it and says so.
  ASSERT_EQ(alone.ordering, CHOLMOD_METIS) << "CHOLMOD chose another ordering for a 24^3 grid";
  for (int round = 0; round < 2; ++round) {
    std::vector<Outcome> got(4);
    std::vector<std::thread> threads;
    for (auto& o : got) threads.emplace_back([&] { o = analyse_factor_solve(m, b); });
    for (auto& t : threads) t.join();
    for (const auto& o : got) {
      EXPECT_EQ(o.factor_entries, alone.factor_entries);
      ASSERT_EQ(o.x.size(), alone.x.size());
      EXPECT_EQ(0, std::memcmp(o.x.data(), alone.x.data(), sizeof(double) * std::size_t(o.x.size())))
          << "a solution differs from the one-thread solution";
    }
  }
}

}  // namespace
