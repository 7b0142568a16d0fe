// Co-kriging on the two-fidelity function of Forrester, Sobester & Keane (2007):
//   f_hi(x) = (6x - 2)^2 sin(12x - 4),   f_lo(x) = A f_hi(x) + B (x - 0.5) - C,  A = 0.5, B = 10, C = -5,
// so f_hi = 2 f_lo - 20 x exactly: rho = 2 and delta(x) = -20 x.
#include <gtest/gtest.h>

#include <cmath>

#include "search/cokriging.hpp"

using namespace fgs::search;

namespace {

double f_hi(double x) { return std::pow(6 * x - 2, 2) * std::sin(12 * x - 4); }
double f_lo(double x) { return 0.5 * f_hi(x) + 10 * (x - 0.5) + 5; }

struct Data {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
};

Data sample(const std::vector<double>& xs, double (*f)(double)) {
  Data d{Eigen::MatrixXd(static_cast<Eigen::Index>(xs.size()), 1),
         Eigen::VectorXd(static_cast<Eigen::Index>(xs.size()))};
  for (std::size_t i = 0; i < xs.size(); ++i) {
    d.x(i, 0) = xs[i];
    d.y(i) = f(xs[i]);
  }
  return d;
}

double rmse(const Surrogate& model) {
  double s = 0;
  const int n = 201;
  for (int i = 0; i < n; ++i) {
    const double x = i / (n - 1.0);
    s += std::pow(model.predict(std::vector<double>{x}).mean - f_hi(x), 2);
  }
  return std::sqrt(s / n);
}

}  // namespace

TEST(CoKriging, RecoversRhoAndBeatsASingleFidelityModel) {
  std::vector<double> lo_x;
  for (int i = 0; i <= 10; ++i) lo_x.push_back(i / 10.0);
  const Data lo = sample(lo_x, f_lo);
  const Data hi = sample({0.0, 0.4, 0.6, 1.0}, f_hi);  // Forrester's four expensive points

  CoKriging ck({0.0}, {1.0});
  ck.fit(lo.x, lo.y, hi.x, hi.y);
  EXPECT_NEAR(ck.rho(), 2.0, 0.1);

  GaussianProcess single({0.0}, {1.0});
  single.fit(hi.x, hi.y, GpFitOptions{});
  const double e_ck = rmse(ck), e_single = rmse(single);
  // The function spans about -6 to 16; four points alone miss the dip near x = 0.75.
  EXPECT_LT(e_ck, 0.5);
  EXPECT_LT(e_ck, 0.2 * e_single) << "co-kriging " << e_ck << ", high data only " << e_single;
  // It interpolates the expensive data and is uncertain between them less than the single model.
  for (int i = 0; i < 4; ++i) {
    const Prediction p = ck.predict(std::vector<double>{hi.x(i, 0)});
    EXPECT_NEAR(p.mean, hi.y(i), 1e-2);
  }
  EXPECT_LT(ck.predict(std::vector<double>{0.75}).variance,
            single.predict(std::vector<double>{0.75}).variance);
}

TEST(CoKriging, RecoversANegativeRhoWithNonNestedPoints) {
  // f_hi = -1.5 f_lo + smooth offset, high points not among the low ones.
  auto lo_f = [](double x) { return std::sin(8 * x) + x; };
  const int n_lo = 15;
  Eigen::MatrixXd xl(n_lo, 1);
  Eigen::VectorXd yl(n_lo);
  for (int i = 0; i < n_lo; ++i) {
    xl(i, 0) = i / (n_lo - 1.0);
    yl(i) = lo_f(xl(i, 0));
  }
  const std::vector<double> hx{0.05, 0.33, 0.52, 0.71, 0.93};
  Eigen::MatrixXd xh(5, 1);
  Eigen::VectorXd yh(5);
  for (int i = 0; i < 5; ++i) {
    xh(i, 0) = hx[i];
    yh(i) = -1.5 * lo_f(hx[i]) + 0.3 * hx[i] + 2;
  }
  CoKriging ck({0.0}, {1.0});
  ck.fit(xl, yl, xh, yh);
  EXPECT_NEAR(ck.rho(), -1.5, 0.1);
}

TEST(CoKriging, ProfileLikelihoodGradientMatchesFiniteDifferences) {
  std::vector<double> lo_x;
  for (int i = 0; i <= 8; ++i) lo_x.push_back(i / 8.0);
  const Data lo = sample(lo_x, f_lo);
  const Data hi = sample({0.05, 0.3, 0.55, 0.8, 0.95}, f_hi);
  CoKriging ck({0.0}, {1.0});
  ck.fit(lo.x, lo.y, hi.x, hi.y);
  const std::vector<double> p{1.7, std::log(0.4), std::log(0.8), std::log(1e-3)};
  std::vector<double> g(4);
  ck.profile_log_likelihood(p, g);
  for (int i = 0; i < 4; ++i) {
    const double h = 1e-5;
    std::vector<double> a = p, b = p;
    a[i] += h;
    b[i] -= h;
    const double fd = (ck.profile_log_likelihood(a) - ck.profile_log_likelihood(b)) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << i;
  }
  // The fitted optimum is a stationary point in rho (an interior optimum).
  std::vector<double> best{ck.rho()};
  for (double t : ck.delta().hyperparameters().to_log()) best.push_back(t);
  ck.profile_log_likelihood(best, g);
  EXPECT_NEAR(g[0], 0.0, 1e-2 * std::max(1.0, std::abs(ck.log_likelihood())));
}

TEST(CoKriging, GradientsOfThePredictionMatchFiniteDifferences) {
  std::vector<double> lo_x;
  for (int i = 0; i <= 10; ++i) lo_x.push_back(i / 10.0);
  const Data lo = sample(lo_x, f_lo);
  const Data hi = sample({0.0, 0.4, 0.6, 1.0}, f_hi);
  CoKriging ck({0.0}, {1.0});
  ck.fit(lo.x, lo.y, hi.x, hi.y);
  std::vector<double> dm(1), dv(1);
  ck.predict(std::vector<double>{0.27}, dm, dv);
  const double h = 1e-6;
  const Prediction a = ck.predict(std::vector<double>{0.27 + h}), b = ck.predict(std::vector<double>{0.27 - h});
  EXPECT_NEAR(dm[0], (a.mean - b.mean) / (2 * h), 1e-4 * std::max(1.0, std::abs(dm[0])));
  EXPECT_NEAR(dv[0], (a.variance - b.variance) / (2 * h), 1e-4 * std::max(1.0, std::abs(dv[0])));
}
