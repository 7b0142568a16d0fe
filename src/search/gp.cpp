#include "search/gp.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/rng.hpp"

namespace fgs::search {

namespace {

constexpr double kSqrt5 = 2.23606797749978969641;
constexpr int kMaxJitterSteps = 8;

/// Matérn 5/2 correlation at scaled distance r, and its factor for derivatives:
/// dk/d(r^2)-type terms all carry (5/3)(1 + sqrt5 r) exp(-sqrt5 r).
inline double matern(double r, double* deriv_factor) {
  const double e = std::exp(-kSqrt5 * r);
  if (deriv_factor) *deriv_factor = (5.0 / 3.0) * (1 + kSqrt5 * r) * e;
  return (1 + kSqrt5 * r + (5.0 / 3.0) * r * r) * e;
}

/// Squared scaled distance between rows of unit-cube inputs.
inline double scaled_sq(const double* a, const double* b, std::size_t d, const double* inv_l2,
                        std::size_t stride_a, std::size_t stride_b) {
  double s = 0;
  for (std::size_t k = 0; k < d; ++k) {
    const double diff = a[k * stride_a] - b[k * stride_b];
    s += diff * diff * inv_l2[k];
  }
  return s;
}

/// Lower Cholesky factor of `k`, adding a growing diagonal jitter when the plain factorisation fails
/// (near-duplicate points with a noise variance at its floor). Returns false if every try failed.
bool factorise(Eigen::MatrixXd k, Eigen::MatrixXd& lower, double& jitter) {
  const Eigen::Index n = k.rows();
  jitter = 0;
  const double base = n > 0 ? k.diagonal().mean() : 1.0;
  for (int step = 0; step <= kMaxJitterSteps; ++step) {
    if (step > 0) {
      const double add = base * 1e-10 * std::pow(10.0, step - 1);
      k.diagonal().array() += add - jitter;
      jitter = add;
    }
    Eigen::LLT<Eigen::MatrixXd> llt(k);
    if (llt.info() != Eigen::Success) continue;
    lower = llt.matrixL();
    bool ok = true;
    for (Eigen::Index i = 0; i < n && ok; ++i) ok = std::isfinite(lower(i, i)) && lower(i, i) > 0;
    if (ok) return true;
  }
  return false;
}

/// Kernel matrix (noise and jitter excluded) on unit-cube inputs.
Eigen::MatrixXd kernel_matrix(const Eigen::MatrixXd& u, const std::vector<double>& inv_l2, double s2) {
  const Eigen::Index n = u.rows();
  const std::size_t d = static_cast<std::size_t>(u.cols());
  const std::size_t stride = static_cast<std::size_t>(u.outerStride());
  Eigen::MatrixXd k(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    k(i, i) = s2;
    for (Eigen::Index j = 0; j < i; ++j) {
      const double r = std::sqrt(scaled_sq(&u(i, 0), &u(j, 0), d, inv_l2.data(), stride, stride));
      k(i, j) = k(j, i) = s2 * matern(r, nullptr);
    }
  }
  return k;
}

/// L^-T L^-1 b for lower factor L.
Eigen::VectorXd chol_solve(const Eigen::MatrixXd& lower, const Eigen::VectorXd& b) {
  Eigen::VectorXd v = lower.triangularView<Eigen::Lower>().solve(b);
  return lower.transpose().triangularView<Eigen::Upper>().solve(v);
}

}  // namespace

std::vector<double> GpHyperparameters::to_log() const {
  std::vector<double> t;
  for (double l : length) t.push_back(std::log(l));
  t.push_back(std::log(signal_variance));
  t.push_back(std::log(noise_variance));
  return t;
}

GpHyperparameters GpHyperparameters::from_log(std::span<const double> t) {
  GpHyperparameters h;
  const std::size_t d = t.size() - 2;
  for (std::size_t i = 0; i < d; ++i) h.length.push_back(std::exp(t[i]));
  h.signal_variance = std::exp(t[d]);
  h.noise_variance = std::exp(t[d + 1]);
  return h;
}

core::Violation GpFitOptions::validate() const {
  using core::broken;
  if (starts < 1) return broken("starts", starts, "must be >= 1");
  if (max_evaluations < 1) return broken("max_evaluations", max_evaluations, "must be >= 1");
  if (!(length_min > 0 && length_min < length_max && std::isfinite(length_max)))
    return broken("length_min", length_min, "0 < length_min < length_max < inf");
  if (!(signal_min > 0 && signal_min < signal_max && std::isfinite(signal_max)))
    return broken("signal_min", signal_min, "0 < signal_min < signal_max < inf");
  if (!(noise_floor > 0 && noise_floor < noise_max && std::isfinite(noise_max)))
    return broken("noise_floor", noise_floor, "0 < noise_floor < noise_max < inf");
  return {};
}

OutputScaling standardising(const Eigen::VectorXd& y) {
  OutputScaling s;
  const Eigen::Index n = y.size();
  if (n == 0) return s;
  s.shift = y.mean();
  if (n < 2) return s;
  const double var = (y.array() - s.shift).square().sum() / static_cast<double>(n - 1);
  const double sd = std::sqrt(var);
  // A zero (or round-off) spread keeps unit scale: a constant function.
  s.scale = sd > 1e-12 * std::max(1.0, std::abs(s.shift)) ? sd : 1.0;
  return s;
}

double gp_log_likelihood(const Eigen::MatrixXd& u, const Eigen::VectorXd& y,
                         std::span<const double> log_theta, std::span<double> grad,
                         bool constant_mean, double* mean_out, Eigen::VectorXd* alpha_out) {
  const Eigen::Index n = u.rows();
  const std::size_t d = static_cast<std::size_t>(u.cols());
  if (log_theta.size() != d + 2 || y.size() != n)
    throw std::invalid_argument("gp_log_likelihood: sizes do not match");
  std::vector<double> inv_l2(d);
  for (std::size_t k = 0; k < d; ++k) inv_l2[k] = std::exp(-2 * log_theta[k]);
  const double s2 = std::exp(log_theta[d]);
  const double noise = std::exp(log_theta[d + 1]);
  if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
  if (n == 0) return 0;

  Eigen::MatrixXd k = kernel_matrix(u, inv_l2, s2);
  Eigen::MatrixXd lower;
  double jitter = 0;
  Eigen::MatrixXd ky = k;
  ky.diagonal().array() += noise;
  if (!factorise(ky, lower, jitter)) return -std::numeric_limits<double>::infinity();

  double mean = 0;
  if (constant_mean) {
    // GLS estimate of the constant mean; by the envelope theorem the profiled likelihood's
    // gradient is the plain one at the estimate.
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(n);
    const Eigen::VectorXd kinv1 = chol_solve(lower, ones);
    mean = kinv1.dot(y) / kinv1.sum();
  }
  if (mean_out) *mean_out = mean;
  const Eigen::VectorXd r = y.array() - mean;
  const Eigen::VectorXd alpha = chol_solve(lower, r);
  if (alpha_out) *alpha_out = alpha;
  double log_det_half = 0;
  for (Eigen::Index i = 0; i < n; ++i) log_det_half += std::log(lower(i, i));
  const double lml = -0.5 * r.dot(alpha) - log_det_half -
                     0.5 * static_cast<double>(n) * std::log(2 * std::numbers::pi);
  if (grad.empty()) return lml;

  // W = alpha alpha^T - K^-1; dL/dtheta = 1/2 tr(W dK/dtheta).
  Eigen::MatrixXd kinv = Eigen::MatrixXd::Identity(n, n);
  lower.triangularView<Eigen::Lower>().solveInPlace(kinv);
  lower.transpose().triangularView<Eigen::Upper>().solveInPlace(kinv);
  const std::size_t stride = static_cast<std::size_t>(u.outerStride());
  double g_signal = 0, trace_w = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double wii = alpha(i) * alpha(i) - kinv(i, i);
    trace_w += wii;
    g_signal += 0.5 * wii * s2;
    for (Eigen::Index j = 0; j < i; ++j) {
      const double wij = alpha(i) * alpha(j) - 0.5 * (kinv(i, j) + kinv(j, i));
      g_signal += wij * k(i, j);  // both (i, j) and (j, i), times 1/2
      double factor = 0;
      const double r2 = scaled_sq(&u(i, 0), &u(j, 0), d, inv_l2.data(), stride, stride);
      matern(std::sqrt(r2), &factor);
      // dk/dlog l_k = s2 (5/3)(1 + sqrt5 r) exp(-sqrt5 r) (u_ik - u_jk)^2 / l_k^2
      const double common = wij * s2 * factor;
      for (std::size_t c = 0; c < d; ++c) {
        const double diff = u(i, c) - u(j, c);
        grad[c] += common * diff * diff * inv_l2[c];
      }
    }
  }
  grad[d] = g_signal;
  grad[d + 1] = 0.5 * noise * trace_w;
  return lml;
}

GaussianProcess::GaussianProcess(std::vector<double> lower, std::vector<double> upper)
    : lower_(std::move(lower)), upper_(std::move(upper)) {
  if (lower_.size() != upper_.size() || lower_.empty())
    throw std::invalid_argument("GaussianProcess: bounds of equal, non-zero size");
  for (std::size_t i = 0; i < lower_.size(); ++i)
    if (!(std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && lower_[i] < upper_[i]))
      throw std::invalid_argument("GaussianProcess: finite bounds with lower < upper");
  hyper_.length.assign(lower_.size(), 0.5);
  u_.resize(0, static_cast<Eigen::Index>(lower_.size()));
}

Eigen::VectorXd GaussianProcess::to_unit(std::span<const double> x) const {
  const std::size_t d = lower_.size();
  if (x.size() != d) throw std::invalid_argument("GaussianProcess: point of the wrong size");
  Eigen::VectorXd u(static_cast<Eigen::Index>(d));
  for (std::size_t k = 0; k < d; ++k) u(k) = (x[k] - lower_[k]) / (upper_[k] - lower_[k]);
  return u;
}

void GaussianProcess::set_data(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                               const GpHyperparameters& hyper, std::optional<OutputScaling> scaling) {
  const std::size_t d = lower_.size();
  if (static_cast<std::size_t>(x.cols()) != d || x.rows() != y.size())
    throw std::invalid_argument("GaussianProcess: data of mismatched sizes");
  if (hyper.length.size() != d)
    throw std::invalid_argument("GaussianProcess: one length scale per variable");
  u_.resize(x.rows(), static_cast<Eigen::Index>(d));
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (std::size_t k = 0; k < d; ++k)
      u_(i, k) = (x(i, k) - lower_[k]) / (upper_[k] - lower_[k]);
  scaling_ = scaling ? *scaling : standardising(y);
  y_ = (y.array() - scaling_.shift) / scaling_.scale;
  hyper_ = hyper;
  condition();
}

void GaussianProcess::condition() {
  const Eigen::Index n = u_.rows();
  jitter_ = 0;
  if (n == 0) {
    chol_.resize(0, 0);
    alpha_.resize(0);
    lml_ = 0;
    return;
  }
  const std::vector<double> t = hyper_.to_log();
  std::vector<double> inv_l2(lower_.size());
  for (std::size_t k = 0; k < inv_l2.size(); ++k) inv_l2[k] = 1 / (hyper_.length[k] * hyper_.length[k]);
  Eigen::MatrixXd k = kernel_matrix(u_, inv_l2, hyper_.signal_variance);
  k.diagonal().array() += hyper_.noise_variance;
  if (!factorise(k, chol_, jitter_))
    throw std::runtime_error("GaussianProcess: kernel matrix not positive definite even with jitter");
  alpha_ = chol_solve(chol_, y_);
  double log_det_half = 0;
  for (Eigen::Index i = 0; i < n; ++i) log_det_half += std::log(chol_(i, i));
  lml_ = -0.5 * y_.dot(alpha_) - log_det_half -
         0.5 * static_cast<double>(n) * std::log(2 * std::numbers::pi);
}

double GaussianProcess::log_marginal_likelihood(std::span<const double> log_theta,
                                                std::span<double> grad) const {
  return gp_log_likelihood(u_, y_, log_theta, grad);
}

namespace {

struct FitContext {
  const Eigen::MatrixXd* u;
  const Eigen::VectorXd* y;
  std::vector<double> best_x;
  double best = -std::numeric_limits<double>::infinity();
};

double fit_objective(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<FitContext*>(data);
  std::vector<double> g(grad ? n : 0);
  const double lml = gp_log_likelihood(*ctx->u, *ctx->y, std::span<const double>(x, n), g);
  if (!std::isfinite(lml)) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return 1e300;
  }
  if (lml > ctx->best) {
    ctx->best = lml;
    ctx->best_x.assign(x, x + n);
  }
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = -g[i];
  return -lml;
}

}  // namespace

void GaussianProcess::fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                          const GpFitOptions& options, const GpHyperparameters* warm) {
  if (const core::Violation v = options.validate(); !v.ok())
    throw std::invalid_argument("GpFitOptions: " + v.text());
  const std::size_t d = lower_.size();
  const unsigned m = static_cast<unsigned>(d + 2);
  std::vector<double> lb(m), ub(m);
  for (std::size_t k = 0; k < d; ++k) {
    lb[k] = std::log(options.length_min);
    ub[k] = std::log(options.length_max);
  }
  lb[d] = std::log(options.signal_min);
  ub[d] = std::log(options.signal_max);
  lb[d + 1] = std::log(options.noise_floor);
  ub[d + 1] = std::log(options.noise_max);
  auto clamp_into = [&](std::vector<double> t) {
    for (unsigned i = 0; i < m; ++i) t[i] = std::clamp(t[i], lb[i], ub[i]);
    return t;
  };

  GpHyperparameters fixed;
  fixed.length.assign(d, 0.5);
  fixed.signal_variance = 1;
  fixed.noise_variance = 1e-4;
  std::vector<std::vector<double>> starts{clamp_into(fixed.to_log())};
  const bool has_warm = warm && warm->length.size() == d;
  if (has_warm) starts.push_back(clamp_into(warm->to_log()));
  core::Rng rng(options.seed, 0x6770u);
  // Random starts inside a central part of the box, where likelihood optima usually lie.
  auto draw = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  while (static_cast<int>(starts.size()) < options.starts + (has_warm ? 1 : 0)) {
    std::vector<double> t(m);
    for (std::size_t k = 0; k < d; ++k) t[k] = draw(std::log(0.05), std::log(3.0));
    t[d] = draw(std::log(0.3), std::log(3.0));
    t[d + 1] = draw(std::log(options.noise_floor), std::log(std::max(options.noise_floor, 1e-2)));
    starts.push_back(clamp_into(t));
  }

  // Standardise once, then fit on the standardised data.
  if (static_cast<std::size_t>(x.cols()) != d || x.rows() != y.size())
    throw std::invalid_argument("GaussianProcess: data of mismatched sizes");
  scaling_ = standardising(y);
  u_.resize(x.rows(), static_cast<Eigen::Index>(d));
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (std::size_t k = 0; k < d; ++k) u_(i, k) = (x(i, k) - lower_[k]) / (upper_[k] - lower_[k]);
  y_ = (y.array() - scaling_.shift) / scaling_.scale;
  if (x.rows() == 0) {
    hyper_ = GpHyperparameters::from_log(starts[has_warm ? 1 : 0]);
    condition();
    return;
  }

  FitContext ctx{&u_, &y_, {}, -std::numeric_limits<double>::infinity()};
  for (auto& start : starts) {
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, m);
    nlopt_set_lower_bounds(opt, lb.data());
    nlopt_set_upper_bounds(opt, ub.data());
    nlopt_set_min_objective(opt, fit_objective, &ctx);
    nlopt_set_maxeval(opt, options.max_evaluations);
    nlopt_set_ftol_rel(opt, 1e-10);
    nlopt_set_xtol_rel(opt, 1e-8);
    double value = 0;
    // Whatever the return code (L-BFGS may stop on round-off), the best point seen counts.
    nlopt_optimize(opt, start.data(), &value);
    nlopt_destroy(opt);
  }
  if (ctx.best_x.empty()) ctx.best_x = starts.front();
  hyper_ = GpHyperparameters::from_log(ctx.best_x);
  condition();
}

GaussianProcess GaussianProcess::conditioned(const Eigen::MatrixXd& x_extra,
                                             const Eigen::VectorXd& y_extra) const {
  const std::size_t d = lower_.size();
  if (static_cast<std::size_t>(x_extra.cols()) != d || x_extra.rows() != y_extra.size())
    throw std::invalid_argument("GaussianProcess: extra data of mismatched sizes");
  GaussianProcess g = *this;
  const Eigen::Index n = u_.rows(), m = x_extra.rows();
  g.u_.conservativeResize(n + m, static_cast<Eigen::Index>(d));
  g.y_.conservativeResize(n + m);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (std::size_t k = 0; k < d; ++k)
      g.u_(n + i, k) = (x_extra(i, k) - lower_[k]) / (upper_[k] - lower_[k]);
    g.y_(n + i) = (y_extra(i) - scaling_.shift) / scaling_.scale;
  }
  g.condition();
  return g;
}

Prediction GaussianProcess::predict(std::span<const double> x, std::span<double> dmean,
                                    std::span<double> dvariance) const {
  const std::size_t d = lower_.size();
  const Eigen::VectorXd us = to_unit(x);
  const double s2 = hyper_.signal_variance;
  const double scale = scaling_.scale;
  const bool want_grad = !dmean.empty() || !dvariance.empty();
  if ((!dmean.empty() && dmean.size() != d) || (!dvariance.empty() && dvariance.size() != d))
    throw std::invalid_argument("GaussianProcess: gradient of the wrong size");
  if (!dmean.empty()) std::fill(dmean.begin(), dmean.end(), 0.0);
  if (!dvariance.empty()) std::fill(dvariance.begin(), dvariance.end(), 0.0);
  const Eigen::Index n = u_.rows();
  if (n == 0) return {scaling_.shift, s2 * scale * scale};

  std::vector<double> inv_l2(d);
  for (std::size_t k = 0; k < d; ++k) inv_l2[k] = 1 / (hyper_.length[k] * hyper_.length[k]);
  Eigen::VectorXd kv(n);
  // dk_j/du_c = -s2 (5/3)(1 + sqrt5 r) exp(-sqrt5 r) (u_c - u_jc) / l_c^2
  Eigen::MatrixXd dk;
  if (want_grad) dk.resize(n, static_cast<Eigen::Index>(d));
  const std::size_t stride = static_cast<std::size_t>(u_.outerStride());
  for (Eigen::Index j = 0; j < n; ++j) {
    double factor = 0;
    const double r = std::sqrt(scaled_sq(us.data(), &u_(j, 0), d, inv_l2.data(), 1, stride));
    kv(j) = s2 * matern(r, want_grad ? &factor : nullptr);
    if (want_grad)
      for (std::size_t c = 0; c < d; ++c) dk(j, c) = -s2 * factor * (us(c) - u_(j, c)) * inv_l2[c];
  }
  const double mean_std = kv.dot(alpha_);
  const Eigen::VectorXd v = chol_.triangularView<Eigen::Lower>().solve(kv);
  double var_std = s2 - v.squaredNorm();
  const bool clamped = !(var_std > 0);
  if (clamped) var_std = 0;
  if (want_grad) {
    for (std::size_t c = 0; c < d; ++c) {
      const double range = upper_[c] - lower_[c];
      if (!dmean.empty()) dmean[c] = scale * dk.col(c).dot(alpha_) / range;
    }
    if (!dvariance.empty() && !clamped) {
      const Eigen::VectorXd w = chol_.transpose().triangularView<Eigen::Upper>().solve(v);
      for (std::size_t c = 0; c < d; ++c)
        dvariance[c] = -2 * scale * scale * dk.col(c).dot(w) / (upper_[c] - lower_[c]);
    }
  }
  return {scaling_.shift + scale * mean_std, scale * scale * var_std};
}

}  // namespace fgs::search
