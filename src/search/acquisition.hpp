#pragma once
/// Closed-form acquisition functions for minimisation under independent normal predictions:
/// expected improvement, probability of staying below a threshold, and the exact two-objective
/// expected hypervolume improvement (EHVI) by decomposition of the non-dominated region into boxes.
#include <array>
#include <vector>

#include "search/pareto.hpp"

namespace fgs::search {

/// Standard normal density phi(z).
double normal_pdf(double z);
/// Standard normal distribution Phi(z) (from erfc: accurate in the lower tail).
double normal_cdf(double z);

/// E[max(0, u - Y)] for Y ~ N(mean, sd^2): the expected improvement below level u (minimisation).
/// sd = 0 gives max(0, u - mean). `d_mean`, `d_sd` (optional) receive its partial derivatives.
double expected_improvement(double u, double mean, double sd, double* d_mean = nullptr,
                            double* d_sd = nullptr);

/// P(Y <= threshold) for Y ~ N(mean, sd^2) (a step at the threshold when sd = 0), with optional
/// partial derivatives.
double probability_below(double threshold, double mean, double sd, double* d_mean = nullptr,
                         double* d_sd = nullptr);

/// Exact expected hypervolume improvement of a point whose two objectives are independent normals,
/// over a fixed front, both objectives minimised. The region that the front does not dominate,
/// bounded above by the reference point, is cut into vertical strips
///   [l_i, u_i] x (-inf, v_i],  i = 0..m  (m front points sorted by f1, l_0 = -inf),
/// and the improvement of an outcome y is the sum over the strips of
///   max(0, u_i - max(y1, l_i)) * max(0, v_i - y2),
/// whose expectation factorises into EI_1(u_i) - EI_1(l_i) times EI_2(v_i) (EI of
/// expected_improvement). Cost O(m) per evaluation after an O(m log m) set-up.
class Ehvi2d {
 public:
  /// `front`: any points (dominated ones and those not strictly below `reference` in both objectives
  /// are dropped); `reference`: upper corner of the measured region (same units).
  Ehvi2d(const std::vector<Point2>& front, Point2 reference);
  /// EHVI at predictive means `mean` and standard deviations `sd` (same units as the front). `grad`
  /// (optional) receives {dE/dmean_1, dE/dmean_2, dE/dsd_1, dE/dsd_2}.
  double value(Point2 mean, Point2 sd, std::array<double, 4>* grad = nullptr) const;
  /// Number of strips (front points kept + 1).
  std::size_t strips() const { return upper1_.size(); }

 private:
  std::vector<double> lower1_, upper1_, upper2_;  ///< per strip; lower1_[0] = -inf
};

/// Augmented Tchebycheff scalarisation of normalised objectives u (ParEGO, Knowles 2006):
/// max(w u1, (1 - w) u2) + rho (w u1 + (1 - w) u2), weight w in [0, 1].
double augmented_tchebycheff(Point2 u, double w, double rho);

}  // namespace fgs::search
