#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/rng.hpp"
#include "search/gp.hpp"

using namespace fgs::search;

namespace {

// Matérn 5/2 written out independently of the library.
double matern52(double r) {
  const double a = std::sqrt(5.0) * r;
  return (1 + a + a * a / 3) * std::exp(-a);
}

double kernel(const std::vector<double>& u, const std::vector<double>& v, const GpHyperparameters& h) {
  double r2 = 0;
  for (std::size_t k = 0; k < u.size(); ++k) r2 += std::pow((u[k] - v[k]) / h.length[k], 2);
  return h.signal_variance * matern52(std::sqrt(r2));
}

// Inverse of a 3 x 3 matrix by its adjugate (no library solve involved).
std::array<std::array<double, 3>, 3> inverse3(const std::array<std::array<double, 3>, 3>& a) {
  std::array<std::array<double, 3>, 3> c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      c[j][i] = a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1];  // transposed cofactor
    }
  const double det = a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0];
  for (auto& row : c)
    for (double& v : row) v /= det;
  return c;
}

Eigen::MatrixXd random_inputs(int n, int d, std::uint64_t seed) {
  fgs::core::Rng rng(seed, 5);
  Eigen::MatrixXd x(n, d);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) x(i, k) = rng.uniform();
  return x;
}

}  // namespace

TEST(GaussianProcess, PosteriorMatchesTheClosedFormOnThreePoints) {
  // Box [0, 2] x [-1, 1]: the unit-cube map halves the first coordinate, shifts the second.
  GaussianProcess gp({0.0, -1.0}, {2.0, 1.0});
  Eigen::MatrixXd x(3, 2);
  x << 0.2, -0.8, 1.0, 0.4, 1.8, 0.0;
  Eigen::VectorXd y(3);
  y << 1.5, -0.5, 2.0;
  GpHyperparameters h;
  h.length = {0.4, 0.7};
  h.signal_variance = 1.3;
  h.noise_variance = 0.01;
  gp.set_data(x, y, h, OutputScaling{0.5, 2.0});  // y_std = (y - 0.5) / 2

  std::vector<std::vector<double>> u(3);
  for (int i = 0; i < 3; ++i) u[i] = {x(i, 0) / 2, (x(i, 1) + 1) / 2};
  std::array<std::array<double, 3>, 3> k{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) k[i][j] = kernel(u[i], u[j], h) + (i == j ? h.noise_variance : 0);
  const auto kinv = inverse3(k);
  const std::array<double, 3> ys{(1.5 - 0.5) / 2, (-0.5 - 0.5) / 2, (2.0 - 0.5) / 2};

  for (const std::vector<double>& xs : {std::vector<double>{0.7, -0.1}, {1.9, 0.9}, {1.0, 0.4}}) {
    const std::vector<double> us{xs[0] / 2, (xs[1] + 1) / 2};
    std::array<double, 3> ks{};
    for (int i = 0; i < 3; ++i) ks[i] = kernel(us, u[i], h);
    double mean = 0, quad = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        mean += ks[i] * kinv[i][j] * ys[j];
        quad += ks[i] * kinv[i][j] * ks[j];
      }
    const Prediction p = gp.predict(xs);
    EXPECT_NEAR(p.mean, 0.5 + 2 * mean, 1e-10);
    EXPECT_NEAR(p.variance, 4 * (h.signal_variance - quad), 1e-10);
  }

  // Log marginal likelihood: -1/2 y^T K^-1 y - 1/2 log det K - 3/2 log 2 pi.
  double quad = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) quad += ys[i] * kinv[i][j] * ys[j];
  const double det = k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1]) -
                     k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0]) +
                     k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0]);
  const double expected = -0.5 * quad - 0.5 * std::log(det) - 1.5 * std::log(2 * std::numbers::pi);
  EXPECT_NEAR(gp.log_likelihood(), expected, 1e-10);
  EXPECT_NEAR(gp.log_marginal_likelihood(h.to_log()), expected, 1e-10);
}

TEST(GaussianProcess, DefaultScalingStandardisesTheOutputs) {
  GaussianProcess gp({0.0}, {1.0});
  Eigen::MatrixXd x(4, 1);
  x << 0.1, 0.4, 0.6, 0.9;
  Eigen::VectorXd y(4);
  y << 10, 12, 14, 20;
  GpHyperparameters h;
  h.length = {0.3};
  gp.set_data(x, y, h);
  EXPECT_NEAR(gp.scaling().shift, 14.0, 1e-12);
  EXPECT_NEAR(gp.scaling().scale, std::sqrt((16 + 4 + 0 + 36) / 3.0), 1e-12);
  // Nearly noise-free: the posterior interpolates the data and is sure there.
  for (int i = 0; i < 4; ++i) {
    const Prediction p = gp.predict(std::vector<double>{x(i, 0)});
    EXPECT_NEAR(p.mean, y(i), 1e-3);
    EXPECT_LT(p.variance, 1e-3);
  }
  // Far from the data the prior returns: mean -> shift, variance -> s2 scale^2.
  GaussianProcess far({0.0}, {100.0});
  h.length = {0.05};  // the data sit in [0, 0.01] of the unit cube, the point at 0.9
  far.set_data(x, y, h);
  const Prediction p = far.predict(std::vector<double>{90.0});
  EXPECT_NEAR(p.mean, 14.0, 1e-6);
  EXPECT_NEAR(p.variance, std::pow(far.scaling().scale, 2), 1e-6);
}

TEST(GaussianProcess, LikelihoodGradientMatchesFiniteDifferences) {
  const int n = 14, d = 3;
  const Eigen::MatrixXd u = random_inputs(n, d, 11);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = std::sin(3 * u(i, 0)) + u(i, 1) * u(i, 2) - 0.4;
  for (bool constant_mean : {false, true}) {
    for (const std::vector<double>& theta :
         {std::vector<double>{std::log(0.3), std::log(0.8), std::log(1.5), std::log(0.9), std::log(1e-3)},
          std::vector<double>{std::log(2.0), std::log(0.1), std::log(0.5), std::log(2.5), std::log(0.2)}}) {
      std::vector<double> grad(theta.size());
      gp_log_likelihood(u, y, theta, grad, constant_mean);
      for (std::size_t i = 0; i < theta.size(); ++i) {
        const double h = 1e-5;
        std::vector<double> a = theta, b = theta;
        a[i] += h;
        b[i] -= h;
        const double fd = (gp_log_likelihood(u, y, a, {}, constant_mean) -
                           gp_log_likelihood(u, y, b, {}, constant_mean)) / (2 * h);
        EXPECT_NEAR(grad[i], fd, 1e-6 * std::max(1.0, std::abs(fd)))
            << "component " << i << " constant_mean " << constant_mean;
      }
    }
  }
}

TEST(GaussianProcess, PredictionGradientsMatchFiniteDifferences) {
  GaussianProcess gp({-1.0, 0.0, 2.0}, {1.0, 5.0, 3.0});
  const Eigen::MatrixXd u = random_inputs(10, 3, 3);
  Eigen::MatrixXd x(10, 3);
  Eigen::VectorXd y(10);
  for (int i = 0; i < 10; ++i) {
    x(i, 0) = -1 + 2 * u(i, 0);
    x(i, 1) = 5 * u(i, 1);
    x(i, 2) = 2 + u(i, 2);
    y(i) = std::cos(x(i, 0)) * x(i, 1) + x(i, 2);
  }
  GpHyperparameters h;
  h.length = {0.4, 0.6, 1.1};
  h.signal_variance = 1.2;
  h.noise_variance = 1e-4;
  gp.set_data(x, y, h);
  const std::vector<double> at{0.1, 2.2, 2.6};
  std::vector<double> dm(3), dv(3);
  gp.predict(at, dm, dv);
  for (int k = 0; k < 3; ++k) {
    const double step = 1e-6;
    std::vector<double> a = at, b = at;
    a[k] += step;
    b[k] -= step;
    const Prediction pa = gp.predict(a), pb = gp.predict(b);
    EXPECT_NEAR(dm[k], (pa.mean - pb.mean) / (2 * step), 1e-5 * std::max(1.0, std::abs(dm[k])));
    EXPECT_NEAR(dv[k], (pa.variance - pb.variance) / (2 * step), 1e-5 * std::max(1.0, std::abs(dv[k])));
  }
}

TEST(GaussianProcess, FitMaximisesTheLikelihoodAndPredictsASmoothFunction) {
  GaussianProcess gp({0.0}, {1.0});
  const int n = 12;
  Eigen::MatrixXd x(n, 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = (i + 0.5) / n;
    y(i) = std::sin(6 * x(i, 0)) + 0.5 * x(i, 0);
  }
  GpFitOptions o;
  o.starts = 4;
  gp.fit(x, y, o);
  // The optimum beats the fixed start and every random one, and has a zero gradient inside bounds.
  GpHyperparameters start;
  start.length = {0.5};
  start.noise_variance = 1e-4;
  EXPECT_GT(gp.log_likelihood(), gp.log_marginal_likelihood(start.to_log()));
  std::vector<double> grad(3);
  gp.log_marginal_likelihood(gp.hyperparameters().to_log(), grad);
  EXPECT_NEAR(grad[0], 0.0, 1e-2);
  EXPECT_NEAR(grad[1], 0.0, 1e-2);
  double worst = 0;
  for (int i = 0; i <= 50; ++i) {
    const double t = i / 50.0;
    worst = std::max(worst, std::abs(gp.predict(std::vector<double>{t}).mean -
                                     (std::sin(6 * t) + 0.5 * t)));
  }
  EXPECT_LT(worst, 0.05);
  // Same seed, same fit; the warm start is an extra run, never a worse result.
  GaussianProcess again({0.0}, {1.0});
  again.fit(x, y, o);
  EXPECT_EQ(again.hyperparameters().length, gp.hyperparameters().length);
  GaussianProcess warm({0.0}, {1.0});
  warm.fit(x, y, o, &gp.hyperparameters());
  EXPECT_GE(warm.log_likelihood(), gp.log_likelihood() - 1e-9);
}

TEST(GaussianProcess, BelieverFantasyKeepsTheMeanAndShrinksTheVariance) {
  GaussianProcess gp({0.0, 0.0}, {1.0, 1.0});
  const Eigen::MatrixXd x = random_inputs(8, 2, 9);
  Eigen::VectorXd y(8);
  for (int i = 0; i < 8; ++i) y(i) = x(i, 0) * x(i, 0) - x(i, 1);
  GpHyperparameters h;
  h.length = {0.3, 0.5};
  gp.set_data(x, y, h);
  const std::vector<double> p{0.45, 0.55}, q{0.5, 0.6};
  Eigen::MatrixXd xp(1, 2);
  xp << p[0], p[1];
  Eigen::VectorXd yp(1);
  yp << gp.predict(p).mean;
  const GaussianProcess f = gp.conditioned(xp, yp);
  EXPECT_EQ(f.size(), 9u);
  EXPECT_NEAR(f.predict(q).mean, gp.predict(q).mean, 1e-8);
  EXPECT_LT(f.predict(q).variance, gp.predict(q).variance);
  EXPECT_LT(f.predict(p).variance, 1e-5);
}

TEST(GaussianProcess, DuplicatePointsAreFactorisedWithJitter) {
  GaussianProcess gp({0.0}, {1.0});
  Eigen::MatrixXd x(3, 1);
  x << 0.5, 0.5, 0.5;
  Eigen::VectorXd y(3);
  y << 1, 1, 1;
  GpHyperparameters h;
  h.length = {0.3};
  h.noise_variance = 1e-300;  // singular without jitter
  gp.set_data(x, y, h);
  EXPECT_GT(gp.jitter(), 0.0);
  EXPECT_NEAR(gp.predict(std::vector<double>{0.5}).mean, 1.0, 1e-6);
}

TEST(GaussianProcess, FitOptionsValidate) {
  GpFitOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.noise_floor = 0;
  EXPECT_EQ(o.validate().key, "noise_floor");
  o = GpFitOptions{};
  o.length_max = o.length_min;
  EXPECT_EQ(o.validate().key, "length_min");
}
