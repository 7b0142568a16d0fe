#include <gtest/gtest.h>

#include "core/grid.hpp"

using fgs::core::Grid3;

TEST(Grid3, IndexIsXFastestAndCoarseningKeepsExtent) {
  Grid3 g{4, 6, 8, 0.1, {-1.0, 2.0, 0.0}};
  EXPECT_EQ(g.size(), 192u);
  EXPECT_EQ(g.index(1, 0, 0), 1u);
  EXPECT_EQ(g.index(0, 1, 0), 4u);
  EXPECT_EQ(g.index(0, 0, 1), 24u);
  auto c = g.center(0, 0, 0);
  EXPECT_DOUBLE_EQ(c[0], -0.95);
  Grid3 coarse = g.coarsened(2);
  EXPECT_EQ(coarse.nx, 2);
  EXPECT_DOUBLE_EQ(coarse.h, 0.2);
  EXPECT_DOUBLE_EQ(coarse.nz * coarse.h, g.nz * g.h);
}
