#pragma once
/// Gaussian-process regression for surrogate-based search: a Matérn 5/2 kernel with one length scale
/// per variable (ARD), inputs mapped onto the unit cube by the variables' bounds, outputs
/// standardised (sample mean and standard deviation, or a caller-given shift and scale), a noise term,
/// and hyperparameters by maximum log marginal likelihood (analytic gradient, NLopt L-BFGS on
/// log-parameters within bounds, several seeded starts). Cholesky factorisations use Eigen's LLT with
/// an increasing diagonal jitter when the kernel matrix is numerically not positive definite.
///
/// Determinism: no Eigen matrix-matrix product is used (Eigen would split those across OpenMP threads
/// with thread-count-dependent blocking), so every result is bit-identical whatever the thread count.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/violation.hpp"

namespace fgs::search {

/// Posterior of a surrogate at one point: mean and variance of the latent (noise-free) function, in
/// the caller's output units (variance in units squared).
struct Prediction {
  double mean = 0;
  double variance = 0;
};

/// Anything that predicts a scalar function of a point: a Gaussian process, a co-kriging model.
class Surrogate {
 public:
  virtual ~Surrogate() = default;
  /// Number of input variables.
  virtual std::size_t dimension() const = 0;
  /// Posterior at x (raw units, size dimension()). When `dmean` / `dvariance` are non-empty (size
  /// dimension()) they receive the gradients of mean and variance with respect to x (raw units).
  virtual Prediction predict(std::span<const double> x, std::span<double> dmean = {},
                             std::span<double> dvariance = {}) const = 0;
};

/// Hyperparameters of the kernel k(u, v) = s2 (1 + sqrt5 r + 5/3 r^2) exp(-sqrt5 r), with
/// r^2 = sum_i (u_i - v_i)^2 / length_i^2 on unit-cube inputs, plus noise variance on the diagonal.
/// s2 and noise are in standardised output units (variance of the standardised outputs = 1).
struct GpHyperparameters {
  std::vector<double> length;  ///< one per variable, unit-cube units
  double signal_variance = 1;  ///< s2
  double noise_variance = 1e-6;
  /// Layout used by the likelihood: [log length_1 .. log length_d, log s2, log noise] (size d + 2).
  std::vector<double> to_log() const;
  /// Inverse of to_log (size d + 2).
  static GpHyperparameters from_log(std::span<const double> log_theta);
};

/// How hyperparameters are fitted.
struct GpFitOptions {
  int starts = 4;              ///< local L-BFGS runs: a fixed start and starts - 1 seeded draws
                               ///< (log-uniform, central part of the bounds); a warm start, when
                               ///< given, runs in addition
  std::uint64_t seed = 1;      ///< seed of the random starts
  int max_evaluations = 150;   ///< likelihood evaluations per start
  double length_min = 1e-2;    ///< bounds of every length scale (unit-cube units)
  double length_max = 20;
  double signal_min = 1e-2;    ///< bounds of s2 (standardised units)
  double signal_max = 50;
  double noise_floor = 1e-6;   ///< lower bound of the noise variance (standardised units)
  double noise_max = 1;
  /// The first rule broken, if any (keys: the member names).
  core::Violation validate() const;
};

/// Output transform y_standardised = (y - shift) / scale.
struct OutputScaling {
  double shift = 0;
  double scale = 1;
};

/// Gaussian-process regression of a scalar function of a point in a box.
class GaussianProcess : public Surrogate {
 public:
  /// A model of `lower.size()` variables on the box [lower, upper] (finite, lower < upper).
  GaussianProcess(std::vector<double> lower, std::vector<double> upper);

  /// Condition on data with fixed hyperparameters. x: n x d (raw units), y: n values. Without
  /// `scaling`, outputs are standardised by their sample mean and standard deviation (1 when n < 2
  /// or all equal). Throws std::invalid_argument on mismatched sizes.
  void set_data(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpHyperparameters& hyper,
                std::optional<OutputScaling> scaling = std::nullopt);
  /// Fit the hyperparameters by maximum log marginal likelihood (multi-start, see GpFitOptions),
  /// then condition on the data. `warm` (optional) is one more start, e.g. the previous fit's.
  /// With no data, keeps the prior (hyperparameters = warm or the fixed start).
  void fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const GpFitOptions& options,
           const GpHyperparameters* warm = nullptr);
  /// A copy conditioned on the data plus (x_extra, y_extra), same hyperparameters and output
  /// scaling (Kriging believer fantasies). x_extra: m x d raw units.
  GaussianProcess conditioned(const Eigen::MatrixXd& x_extra, const Eigen::VectorXd& y_extra) const;

  /// Number of variables.
  std::size_t dimension() const override { return lower_.size(); }
  /// Posterior of the latent function in raw output units (see Surrogate::predict). With no data,
  /// the prior: mean = shift, variance = s2 scale^2.
  Prediction predict(std::span<const double> x, std::span<double> dmean = {},
                     std::span<double> dvariance = {}) const override;

  /// Log marginal likelihood of the current (standardised) data at `log_theta` (layout of
  /// GpHyperparameters::to_log); `grad` (empty or size d + 2) receives its gradient.
  double log_marginal_likelihood(std::span<const double> log_theta, std::span<double> grad = {}) const;

  /// Current hyperparameters and output scaling.
  const GpHyperparameters& hyperparameters() const { return hyper_; }
  const OutputScaling& scaling() const { return scaling_; }
  /// Log marginal likelihood of the standardised data at the current hyperparameters.
  double log_likelihood() const { return lml_; }
  /// Number of training points.
  std::size_t size() const { return static_cast<std::size_t>(u_.rows()); }
  /// Diagonal jitter that the last factorisation needed (0 when none), standardised units.
  double jitter() const { return jitter_; }
  /// Training inputs mapped onto the unit cube (n x d).
  const Eigen::MatrixXd& unit_inputs() const { return u_; }
  /// Map of raw point x onto the unit cube.
  Eigen::VectorXd to_unit(std::span<const double> x) const;

 private:
  void condition();

  std::vector<double> lower_, upper_;
  Eigen::MatrixXd u_;   ///< unit-cube inputs, n x d
  Eigen::VectorXd y_;   ///< standardised outputs
  GpHyperparameters hyper_;
  OutputScaling scaling_;
  Eigen::MatrixXd chol_;  ///< lower Cholesky factor of K + (noise + jitter) I
  Eigen::VectorXd alpha_; ///< (K + noise I)^-1 y
  double lml_ = 0;
  double jitter_ = 0;
};

/// Log marginal likelihood of targets y at unit-cube inputs u (n x d) under a GP with the Matérn 5/2
/// ARD kernel at `log_theta` (layout of GpHyperparameters::to_log): zero mean, or with
/// `constant_mean` a constant mean estimated by generalised least squares (profiled, returned in
/// `*mean_out`). `grad` (empty or size d + 2) receives the gradient with respect to log_theta;
/// `alpha_out` (optional) K^-1 (y - mean), so that the gradient with respect to y is -alpha.
/// Returns -inf when the kernel matrix cannot be factorised even with jitter.
double gp_log_likelihood(const Eigen::MatrixXd& u, const Eigen::VectorXd& y,
                         std::span<const double> log_theta, std::span<double> grad,
                         bool constant_mean = false, double* mean_out = nullptr,
                         Eigen::VectorXd* alpha_out = nullptr);

/// Sample mean and standard deviation of y as an output scaling (scale 1 when fewer than 2 values or
/// a zero spread).
OutputScaling standardising(const Eigen::VectorXd& y);

}  // namespace fgs::search
