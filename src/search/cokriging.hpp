#pragma once
/// Two-fidelity surrogate by autoregressive co-kriging (Kennedy & O'Hagan 2000):
///   f_hi(x) = rho f_lo(x) + delta(x),
/// with independent Gaussian processes for f_lo and delta (Matérn 5/2 ARD, see gp.hpp). It is fitted
/// in the recursive form of Le Gratiet & Garnier (2014), which equals Kennedy & O'Hagan's when the
/// high-fidelity points are a subset of the low-fidelity ones and otherwise uses the low model's
/// posterior mean at the high points:
///   1. the low-fidelity GP on the low data (maximum likelihood, as GaussianProcess::fit);
///   2. rho, a constant mean of delta (generalised least squares, profiled out) and delta's
///      hyperparameters by maximum likelihood of the high data's residuals
///      y_hi - rho mu_lo(x_hi), jointly, by L-BFGS from several starts (analytic gradient; rho's
///      starting value from the ordinary least-squares fit of y_hi on mu_lo(x_hi)).
/// Prediction: mean rho mu_lo + mu_delta, variance rho^2 var_lo + var_delta.
///
/// Usage in a driver: evaluate many cheap points and a few dear ones, fit(), then use the object
/// wherever a Surrogate is taken (e.g. as the objective model of an acquisition), and report the
/// front only from points evaluated on the high fidelity.
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include "search/gp.hpp"

namespace fgs::search {

/// Fit settings of the co-kriging model.
struct CoKrigingOptions {
  /// Defaults: see `delta`.
  CoKrigingOptions();
  GpFitOptions low;        ///< the low-fidelity GP's fit
  /// Bounds and starts of the joint fit of rho and delta's hyperparameters (outputs standardised by
  /// the high data's standard deviation). The profiled likelihood is often multimodal in rho (a
  /// smooth discrepancy at the right rho against a small, rough one at another), so it gets more
  /// starts than a plain fit (10) and a larger signal bound (1e3: a near-linear discrepancy is a
  /// long length scale with a large variance). Starts: rho from least squares of y_hi on
  /// (1, mu_lo) and, with more than d + 2 high points, on (1, mu_lo, x) (exact for a discrepancy
  /// linear in x) at fixed hyperparameters; the rest stratified over rho's bounds with log-uniform
  /// hyperparameters.
  GpFitOptions delta;
  double rho_bound = 10;   ///< |rho| <= rho_bound * sd(y_hi) / sd(mu_lo(x_hi)) (scale-free bound)
  /// The first rule broken, if any (keys: the member names, "low.starts").
  core::Violation validate() const;
};

/// The two-fidelity model described above.
class CoKriging : public Surrogate {
 public:
  /// A model on the box [lower, upper] (as GaussianProcess).
  CoKriging(std::vector<double> lower, std::vector<double> upper);
  /// Fit on low-fidelity data (x_lo: n_lo x d raw units, y_lo: n_lo) and high-fidelity data
  /// (x_hi: n_hi x d, y_hi: n_hi, n_hi >= 2). Throws std::invalid_argument on bad sizes or options.
  void fit(const Eigen::MatrixXd& x_lo, const Eigen::VectorXd& y_lo, const Eigen::MatrixXd& x_hi,
           const Eigen::VectorXd& y_hi, const CoKrigingOptions& options = {});

  /// Number of variables.
  std::size_t dimension() const override { return low_.dimension(); }
  /// A copy whose discrepancy is also conditioned on high-fidelity values y_extra at x_extra
  /// (m x d raw units), same rho and hyperparameters (Kriging believer fantasies).
  CoKriging conditioned(const Eigen::MatrixXd& x_extra, const Eigen::VectorXd& y_extra) const;
  /// High-fidelity posterior (see Surrogate::predict), raw units.
  Prediction predict(std::span<const double> x, std::span<double> dmean = {},
                     std::span<double> dvariance = {}) const override;

  /// The fitted scale factor between fidelities.
  double rho() const { return rho_; }
  /// The low-fidelity model and the discrepancy model.
  const GaussianProcess& low() const { return low_; }
  const GaussianProcess& delta() const { return delta_; }
  /// Profiled log likelihood of the high data at the optimum (residual model).
  double log_likelihood() const { return lml_; }

  /// Profiled log likelihood of the high data's residuals as a function of p = [rho, log theta of
  /// delta (GpHyperparameters::to_log layout)], with gradient (empty or size d + 3); needs fit()
  /// to have stored the data. Exposed for tests.
  double profile_log_likelihood(std::span<const double> p, std::span<double> grad = {}) const;

 private:
  GaussianProcess low_, delta_;
  Eigen::MatrixXd u_hi_;   ///< high inputs on the unit cube
  Eigen::VectorXd y_hi_;   ///< high outputs scaled by scale_
  Eigen::VectorXd m_hi_;   ///< low posterior mean at the high inputs, scaled by scale_
  double scale_ = 1;       ///< sd of y_hi (the residual model's output unit)
  double rho_ = 1;
  double lml_ = 0;
};

}  // namespace fgs::search
