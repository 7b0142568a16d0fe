#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.hpp"

using fgs::core::Rng;

TEST(Rng, SameSeedAndStreamSameSequence) {
  Rng a(42, 7), b(42, 7);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next(), b.next());
}

TEST(Rng, StreamsDiffer) {
  Rng a(42, 0), b(42, 1), c(43, 0);
  int same_ab = 0, same_ac = 0;
  for (int i = 0; i < 1000; ++i) {
    auto x = a.next();
    same_ab += x == b.next();
    same_ac += x == c.next();
  }
  EXPECT_EQ(same_ab, 0);
  EXPECT_EQ(same_ac, 0);
}

TEST(Rng, UniformMomentsAndBelowIsUnbiased) {
  Rng r(1, 2);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  std::vector<int> counts(6, 0);
  for (int i = 0; i < n; ++i) {
    double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    counts[r.below(6)]++;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sum2 / n - std::pow(sum / n, 2), 1.0 / 12.0, 0.002);
  for (int c : counts) EXPECT_NEAR(double(c) / n, 1.0 / 6.0, 0.005);
}
