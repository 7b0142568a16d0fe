#include <gtest/gtest.h>

#include <cmath>

#include "search/pareto.hpp"

using namespace fgs::search;

TEST(NonDominated, KeepsOnlyUndominatedSortedByFirstObjective) {
  const std::vector<Point2> pts = {{1, 5}, {2, 3}, {2, 4}, {3, 3}, {0.5, 6}, {4, 1}, {2, 3}, {NAN, 0}};
  const auto front = non_dominated(pts);
  ASSERT_EQ(front.size(), 4u);
  EXPECT_EQ(front[0], 4u);  // (0.5, 6)
  EXPECT_EQ(front[1], 0u);  // (1, 5)
  EXPECT_EQ(front[2], 1u);  // first copy of (2, 3)
  EXPECT_EQ(front[3], 5u);  // (4, 1)
}

TEST(Hypervolume, RectanglesAndStaircase) {
  EXPECT_DOUBLE_EQ(hypervolume_2d({{0, 0}}, {1, 1}), 1.0);
  EXPECT_DOUBLE_EQ(hypervolume_2d({{0.5, 0.5}}, {1, 1}), 0.25);
  // Staircase: (0,1),(1,0) to (2,2): 2*1 + 1*2 - 1*1 = 3.
  EXPECT_DOUBLE_EQ(hypervolume_2d({{0, 1}, {1, 0}}, {2, 2}), 3.0);
  // Dominated and outside points add nothing.
  EXPECT_DOUBLE_EQ(hypervolume_2d({{0, 1}, {1, 0}, {1.5, 1.5}, {3, -1}, {-1, 5}}, {2, 2}), 3.0);
  EXPECT_DOUBLE_EQ(hypervolume_2d({}, {1, 1}), 0.0);
}

TEST(Hypervolume, DenseSampleOfAnalyticFrontConvergesToIntegral) {
  for (bool convex : {true, false}) {
    std::vector<Point2> pts;
    const int n = 20000;
    for (int i = 0; i <= n; ++i) {
      const double f1 = double(i) / n;
      pts.push_back({f1, convex ? 1 - std::sqrt(f1) : 1 - f1 * f1});
    }
    const double exact = 1.21 - (convex ? 1.0 / 3.0 : 2.0 / 3.0);
    EXPECT_NEAR(hypervolume_2d(pts, {1.1, 1.1}), exact, 1e-4) << convex;
  }
}

TEST(Normalisation, MapsIdealAndNadirToZeroAndOne) {
  Normalisation n;
  n.ideal = {-3, 10};
  n.nadir = {5, 20};
  EXPECT_DOUBLE_EQ(n.normalise(0, -3), 0);
  EXPECT_DOUBLE_EQ(n.normalise(0, 5), 1);
  EXPECT_DOUBLE_EQ(n.normalise(1, 15), 0.5);
  EXPECT_DOUBLE_EQ(n.denormalise(1, 0.5), 15);
}
