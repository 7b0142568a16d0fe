#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.hpp"
#include "search/acquisition.hpp"

using namespace fgs::search;

namespace {

double normal(fgs::core::Rng& rng) {
  const double a = 1 - rng.uniform(), b = rng.uniform();
  return std::sqrt(-2 * std::log(a)) * std::cos(2 * M_PI * b);
}

struct McEstimate {
  double mean = 0;
  double standard_error = 0;
};

// Hypervolume improvement of y over `front`, averaged over samples of independent normals.
McEstimate monte_carlo_ehvi(const std::vector<Point2>& front, Point2 ref, Point2 mean, Point2 sd,
                            int samples, std::uint64_t seed) {
  fgs::core::Rng rng(seed, 17);
  const double base = hypervolume_2d(front, ref);
  double sum = 0, sum2 = 0;
  std::vector<Point2> with = front;
  with.push_back({0, 0});
  for (int s = 0; s < samples; ++s) {
    with.back() = {mean[0] + sd[0] * normal(rng), mean[1] + sd[1] * normal(rng)};
    const double gain = hypervolume_2d(with, ref) - base;
    sum += gain;
    sum2 += gain * gain;
  }
  McEstimate e;
  e.mean = sum / samples;
  e.standard_error = std::sqrt(std::max(0.0, sum2 / samples - e.mean * e.mean) / samples);
  return e;
}

}  // namespace

TEST(Acquisition, NormalFunctionsAndExpectedImprovement) {
  EXPECT_NEAR(normal_cdf(0), 0.5, 1e-15);
  EXPECT_NEAR(normal_cdf(1.959963984540054), 0.975, 1e-12);
  EXPECT_NEAR(normal_pdf(0), 1 / std::sqrt(2 * M_PI), 1e-15);
  EXPECT_GT(normal_cdf(-30), 0.0);  // erfc keeps the lower tail
  // EI = (u - m) Phi(z) + s phi(z); at u = m it is s / sqrt(2 pi).
  EXPECT_NEAR(expected_improvement(1, 1, 2), 2 / std::sqrt(2 * M_PI), 1e-14);
  EXPECT_DOUBLE_EQ(expected_improvement(1, 0.25, 0), 0.75);
  EXPECT_DOUBLE_EQ(expected_improvement(1, 3, 0), 0.0);
  EXPECT_DOUBLE_EQ(expected_improvement(-INFINITY, 0, 1), 0.0);
  double dm = 0, ds = 0;
  expected_improvement(0.3, -0.2, 0.7, &dm, &ds);
  const double h = 1e-6;
  EXPECT_NEAR(dm, (expected_improvement(0.3, -0.2 + h, 0.7) - expected_improvement(0.3, -0.2 - h, 0.7)) / (2 * h), 1e-7);
  EXPECT_NEAR(ds, (expected_improvement(0.3, -0.2, 0.7 + h) - expected_improvement(0.3, -0.2, 0.7 - h)) / (2 * h), 1e-7);
  probability_below(0.1, 0.4, 0.3, &dm, &ds);
  EXPECT_NEAR(dm, (probability_below(0.1, 0.4 + h, 0.3) - probability_below(0.1, 0.4 - h, 0.3)) / (2 * h), 1e-7);
  EXPECT_NEAR(ds, (probability_below(0.1, 0.4, 0.3 + h) - probability_below(0.1, 0.4, 0.3 - h)) / (2 * h), 1e-7);
}

TEST(Acquisition, EhviWithoutAFrontIsTheProductOfTwoImprovements) {
  const Ehvi2d e({}, {1.1, 1.1});
  EXPECT_EQ(e.strips(), 1u);
  EXPECT_NEAR(e.value({0.3, 0.5}, {0.2, 0.1}),
              expected_improvement(1.1, 0.3, 0.2) * expected_improvement(1.1, 0.5, 0.1), 1e-15);
  // A sure point: its own box.
  EXPECT_NEAR(e.value({0.1, 0.6}, {0, 0}), 1.0 * 0.5, 1e-15);
}

TEST(Acquisition, EhviMatchesMonteCarlo) {
  // A front with a dominated point and one outside the reference (both must be ignored).
  const std::vector<Point2> front{{0.1, 0.9}, {0.3, 0.5}, {0.35, 0.6}, {0.6, 0.3}, {0.9, 0.05}, {1.3, -0.1}};
  const Point2 ref{1.1, 1.1};
  const Ehvi2d e(front, ref);
  EXPECT_EQ(e.strips(), 5u);
  struct Case {
    Point2 mean, sd;
  };
  for (const Case& c : {Case{{0.4, 0.4}, {0.1, 0.1}}, Case{{0.2, 0.3}, {0.3, 0.05}},
                        Case{{0.8, 0.8}, {0.2, 0.3}}, Case{{-0.2, 1.2}, {0.4, 0.4}},
                        Case{{0.5, 0.45}, {0.02, 0.02}}}) {
    const double exact = e.value(c.mean, c.sd);
    const McEstimate mc = monte_carlo_ehvi(front, ref, c.mean, c.sd, 200000, 3);
    EXPECT_NEAR(exact, mc.mean, 4 * mc.standard_error + 1e-12)
        << "mean " << c.mean[0] << "," << c.mean[1] << " sd " << c.sd[0] << "," << c.sd[1]
        << " se " << mc.standard_error;
    EXPECT_GT(mc.standard_error, 0.0);
  }
}

TEST(Acquisition, EhviGradientMatchesFiniteDifferences) {
  const std::vector<Point2> front{{0.1, 0.9}, {0.3, 0.5}, {0.6, 0.3}, {0.9, 0.05}};
  const Ehvi2d e(front, {1.1, 1.1});
  const Point2 mean{0.45, 0.35}, sd{0.15, 0.2};
  std::array<double, 4> g{};
  e.value(mean, sd, &g);
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i) {
    Point2 ma = mean, mb = mean, sa = sd, sb = sd;
    if (i < 2) {
      ma[i] += h;
      mb[i] -= h;
    } else {
      sa[i - 2] += h;
      sb[i - 2] -= h;
    }
    const double fd = (e.value(ma, sa) - e.value(mb, sb)) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-7) << i;
  }
}

TEST(Acquisition, AugmentedTchebycheff) {
  EXPECT_DOUBLE_EQ(augmented_tchebycheff({0.2, 0.8}, 0.5, 0.0), 0.4);
  EXPECT_DOUBLE_EQ(augmented_tchebycheff({0.2, 0.8}, 0.5, 0.1), 0.4 + 0.1 * 0.5);
  EXPECT_DOUBLE_EQ(augmented_tchebycheff({0.2, 0.8}, 1.0, 0.0), 0.2);
}
