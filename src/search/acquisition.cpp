#include "search/acquisition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace fgs::search {

double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * std::numbers::pi); }

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

double expected_improvement(double u, double mean, double sd, double* d_mean, double* d_sd) {
  if (std::isinf(u)) {
    // u = -inf: nothing lies below it; u = +inf is not a level this module asks for.
    if (d_mean) *d_mean = 0;
    if (d_sd) *d_sd = 0;
    return u < 0 ? 0.0 : std::numeric_limits<double>::infinity();
  }
  if (!(sd > 0)) {
    if (d_mean) *d_mean = u > mean ? -1.0 : 0.0;
    if (d_sd) *d_sd = 0;
    return std::max(0.0, u - mean);
  }
  const double z = (u - mean) / sd;
  const double cdf = normal_cdf(z), pdf = normal_pdf(z);
  if (d_mean) *d_mean = -cdf;
  if (d_sd) *d_sd = pdf;
  // (u - mean) Phi(z) + sd phi(z); never negative (round-off in the far lower tail).
  return std::max(0.0, sd * (z * cdf + pdf));
}

double probability_below(double threshold, double mean, double sd, double* d_mean, double* d_sd) {
  if (!(sd > 0)) {
    if (d_mean) *d_mean = 0;
    if (d_sd) *d_sd = 0;
    return mean <= threshold ? 1.0 : 0.0;
  }
  const double z = (threshold - mean) / sd;
  const double pdf = normal_pdf(z);
  if (d_mean) *d_mean = -pdf / sd;
  if (d_sd) *d_sd = -pdf * z / sd;
  return normal_cdf(z);
}

Ehvi2d::Ehvi2d(const std::vector<Point2>& front, Point2 reference) {
  std::vector<Point2> inside;
  for (const auto& p : front)
    if (p[0] < reference[0] && p[1] < reference[1]) inside.push_back(p);
  const auto order = non_dominated(inside);  // sorted by f1 ascending, f2 strictly descending
  const double inf = std::numeric_limits<double>::infinity();
  // Strip 0 lies left of the first point and reaches up to the reference; strip i >= 1 starts at
  // point i's f1, ends at the next point's f1 (or the reference) and reaches up to point i's f2.
  lower1_.push_back(-inf);
  upper2_.push_back(reference[1]);
  for (std::size_t i : order) {
    upper1_.push_back(inside[i][0]);
    lower1_.push_back(inside[i][0]);
    upper2_.push_back(inside[i][1]);
  }
  upper1_.push_back(reference[0]);
}

double Ehvi2d::value(Point2 mean, Point2 sd, std::array<double, 4>* grad) const {
  double total = 0;
  std::array<double, 4> g{0, 0, 0, 0};
  // EI_1 at the strip bounds: upper1_[i] == lower1_[i + 1], so each level is computed once.
  double lower_ei = 0, lower_dm = 0, lower_ds = 0;  // at lower1_[0] = -inf
  for (std::size_t i = 0; i < upper1_.size(); ++i) {
    double um = 0, us = 0, vm = 0, vs = 0;
    const double upper_ei = expected_improvement(upper1_[i], mean[0], sd[0], &um, &us);
    const double width = upper_ei - lower_ei;
    const double height = expected_improvement(upper2_[i], mean[1], sd[1], &vm, &vs);
    total += width * height;
    if (grad) {
      g[0] += (um - lower_dm) * height;
      g[2] += (us - lower_ds) * height;
      g[1] += width * vm;
      g[3] += width * vs;
    }
    lower_ei = upper_ei;
    lower_dm = um;
    lower_ds = us;
  }
  if (grad) *grad = g;
  return std::max(0.0, total);
}

double augmented_tchebycheff(Point2 u, double w, double rho) {
  const double a = w * u[0], b = (1 - w) * u[1];
  return std::max(a, b) + rho * (a + b);
}

}  // namespace fgs::search
