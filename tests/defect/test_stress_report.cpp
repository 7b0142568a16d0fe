#include <gtest/gtest.h>

#include <cmath>

#include "defect/stress_report.hpp"

using fgs::core::Grid3;
using namespace fgs::defect;

TEST(StressReport, WeightedPercentileOfKnownDistributions) {
  // 1000 equal weights with values 1..1000: the 99th percentile is 990, the 99.9th 999.
  std::vector<float> v(1000), w(1000, 1.0f);
  for (int i = 0; i < 1000; ++i) v[i] = float(1000 - i);  // any order
  EXPECT_EQ(weighted_percentile(v, w, 0.99), 990.0f);
  EXPECT_EQ(weighted_percentile(v, w, 0.999), 999.0f);
  EXPECT_EQ(weighted_percentile(v, w, 1.0), 1000.0f);
  EXPECT_EQ(weighted_percentile(v, w, 0.0), 1.0f);
  // Weights matter: one element with half the weight at value 5 pulls the median there.
  std::vector<float> v2{1, 5, 9}, w2{1, 2, 1};
  EXPECT_EQ(weighted_percentile(v2, w2, 0.5), 5.0f);
  EXPECT_EQ(weighted_percentile(v2, w2, 0.76), 9.0f);
  std::vector<float> zero{0, 0, 0};
  EXPECT_EQ(weighted_percentile(v2, zero, 0.5), 0.0f);
}

TEST(StressReport, PeakPercentilesAndQuadrantOfASyntheticField) {
  // 20 x 20 x 10 elements of 0.5 mm centred on the axis; scaffold where r < 4 mm.
  Grid3 g{20, 20, 10, 0.5, {-5.0, -5.0, 0.0}};
  std::vector<float> vm(g.size(), 0.0f), frac(g.size(), 0.0f);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const auto c = g.center(i, j, k);
        const std::size_t e = g.index(i, j, k);
        if (std::hypot(c[0], c[1]) < 4.0) frac[e] = 0.5f;
        vm[e] = float(10.0 + c[0] + 2.0 * c[1]);  // grows towards +x, +y
      }
  // A spike outside the scaffold must not count.
  vm[g.index(19, 19, 0)] = 1e6f;
  const StressReport r = scaffold_stress_report(g, vm, frac);
  EXPECT_GT(r.scaffold_elements, 100u);
  EXPECT_NEAR(r.scaffold_volume_mm3, r.scaffold_elements * 0.5 * 0.125, 1e-9);
  // Max of 10 + x + 2y over centres inside r < 4: at the direction (1, 2)/sqrt5.
  EXPECT_GT(r.max_MPa, 10.0 + 4.0 * std::sqrt(5.0) - 1.0);
  EXPECT_LT(r.max_MPa, 10.0 + 4.0 * std::sqrt(5.0));
  EXPECT_EQ(r.quadrant, "+x+y");
  EXPECT_GT(r.peak_mm[0], 0.0);
  EXPECT_GT(r.peak_mm[1], 0.0);
  EXPECT_EQ(r.peak_mm, g.center(r.peak_element[0], r.peak_element[1], r.peak_element[2]));
  EXPECT_LE(r.p99_MPa, r.p999_MPa);
  EXPECT_LE(r.p999_MPa, r.max_MPa);
  EXPECT_GT(r.p99_MPa, 10.0);
  // Mirror the field: the peak moves to -x-y.
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const auto c = g.center(i, j, k);
        vm[g.index(i, j, k)] = float(10.0 - c[0] - 2.0 * c[1]);
      }
  EXPECT_EQ(scaffold_stress_report(g, vm, frac).quadrant, "-x-y");
  // No scaffold: an empty report.
  std::vector<float> none(g.size(), 0.0f);
  const StressReport e = scaffold_stress_report(g, vm, none);
  EXPECT_EQ(e.scaffold_elements, 0u);
  EXPECT_EQ(e.max_MPa, 0.0);
}
