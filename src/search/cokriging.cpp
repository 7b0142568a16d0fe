#include "search/cokriging.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/rng.hpp"

namespace fgs::search {

CoKrigingOptions::CoKrigingOptions() {
  delta.starts = 10;
  delta.signal_max = 1e3;
}

core::Violation CoKrigingOptions::validate() const {
  if (auto v = low.validate(); !v.ok()) return v.nested("low");
  if (auto v = delta.validate(); !v.ok()) return v.nested("delta");
  if (!(rho_bound > 0 && std::isfinite(rho_bound)))
    return core::broken("rho_bound", rho_bound, "must be a finite number > 0");
  return {};
}

CoKriging::CoKriging(std::vector<double> lower, std::vector<double> upper)
    : low_(lower, upper), delta_(lower, upper) {}

double CoKriging::profile_log_likelihood(std::span<const double> p, std::span<double> grad) const {
  const std::size_t d = static_cast<std::size_t>(u_hi_.cols());
  if (p.size() != d + 3 || (!grad.empty() && grad.size() != d + 3))
    throw std::invalid_argument("CoKriging::profile_log_likelihood: parameters of size d + 3");
  const double rho = p[0];
  const Eigen::VectorXd r = y_hi_ - rho * m_hi_;
  Eigen::VectorXd alpha;
  double mean = 0;
  const double lml = gp_log_likelihood(u_hi_, r, p.subspan(1), grad.empty() ? grad : grad.subspan(1),
                                       true, &mean, &alpha);
  // d lml / d r = -alpha and d r / d rho = -m; the GLS mean drops out (envelope theorem).
  if (!grad.empty()) grad[0] = std::isfinite(lml) ? alpha.dot(m_hi_) : 0.0;
  return lml;
}

namespace {

struct ProfileContext {
  const CoKriging* model;
  std::vector<double> best_p;
  double best = -std::numeric_limits<double>::infinity();
};

double profile_objective(unsigned n, const double* p, double* grad, void* data) {
  auto* ctx = static_cast<ProfileContext*>(data);
  std::vector<double> g(grad ? n : 0);
  const double lml = ctx->model->profile_log_likelihood(std::span<const double>(p, n), g);
  if (!std::isfinite(lml)) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return 1e300;
  }
  if (lml > ctx->best) {
    ctx->best = lml;
    ctx->best_p.assign(p, p + n);
  }
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = -g[i];
  return -lml;
}

}  // namespace

void CoKriging::fit(const Eigen::MatrixXd& x_lo, const Eigen::VectorXd& y_lo,
                    const Eigen::MatrixXd& x_hi, const Eigen::VectorXd& y_hi,
                    const CoKrigingOptions& options) {
  if (const core::Violation v = options.validate(); !v.ok())
    throw std::invalid_argument("CoKrigingOptions: " + v.text());
  const std::size_t d = dimension();
  const Eigen::Index n = x_hi.rows();
  if (static_cast<std::size_t>(x_hi.cols()) != d || y_hi.size() != n || n < 2)
    throw std::invalid_argument("CoKriging: at least 2 high-fidelity points of matching sizes");
  low_.fit(x_lo, y_lo, options.low);

  scale_ = standardising(y_hi).scale;
  u_hi_.resize(n, static_cast<Eigen::Index>(d));
  m_hi_.resize(n);
  Eigen::VectorXd m_raw(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    std::vector<double> x(d);
    for (std::size_t k = 0; k < d; ++k) x[k] = x_hi(i, k);
    u_hi_.row(i) = low_.to_unit(x).transpose();
    m_raw(i) = low_.predict(x).mean;
  }
  y_hi_ = y_hi / scale_;
  m_hi_ = m_raw / scale_;

  // rho's bound and start: ordinary least squares of y_hi on (1, m).
  const double m_mean = m_hi_.mean(), y_mean = y_hi_.mean();
  const double sxx = (m_hi_.array() - m_mean).square().sum();
  const double sxy = ((m_hi_.array() - m_mean) * (y_hi_.array() - y_mean)).sum();
  const double m_sd = std::sqrt(sxx / static_cast<double>(n - 1));
  const double bound = options.rho_bound / (m_sd > 1e-12 ? m_sd : 1.0);
  const double rho0 = std::clamp(sxx > 0 ? sxy / sxx : 1.0, -bound, bound);

  const GpFitOptions& o = options.delta;
  const unsigned np = static_cast<unsigned>(d + 3);
  std::vector<double> lb(np), ub(np);
  lb[0] = -bound;
  ub[0] = bound;
  for (std::size_t k = 0; k < d; ++k) {
    lb[1 + k] = std::log(o.length_min);
    ub[1 + k] = std::log(o.length_max);
  }
  lb[1 + d] = std::log(o.signal_min);
  ub[1 + d] = std::log(o.signal_max);
  lb[2 + d] = std::log(o.noise_floor);
  ub[2 + d] = std::log(o.noise_max);
  std::vector<std::vector<double>> starts;
  core::Rng rng(o.seed, 0x636f6bu);
  auto log_uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  // rho from least squares of y_hi on (1, m, x): exact when the discrepancy is linear in x, and a
  // start near the narrow likelihood ridge such a discrepancy makes. Needs n > d + 2.
  std::optional<double> rho_trend;
  if (n > static_cast<Eigen::Index>(d) + 2) {
    Eigen::MatrixXd a(n, static_cast<Eigen::Index>(d) + 2);
    for (Eigen::Index i = 0; i < n; ++i) {
      a(i, 0) = 1;
      a(i, 1) = m_hi_(i);
      for (std::size_t k = 0; k < d; ++k) a(i, 2 + k) = u_hi_(i, k);
    }
    const Eigen::VectorXd beta = a.colPivHouseholderQr().solve(y_hi_);
    if (std::isfinite(beta(1))) rho_trend = std::clamp(beta(1), -bound, bound);
  }
  auto fixed_start = [&](double rho, double length, double signal) {
    std::vector<double> p(np);
    p[0] = rho;
    for (std::size_t k = 0; k < d; ++k) p[1 + k] = std::log(length);
    p[1 + d] = std::log(signal);
    p[2 + d] = std::log(1e-4);
    return p;
  };
  starts.push_back(fixed_start(rho0, 0.5, 1.0));
  if (rho_trend) {
    starts.push_back(fixed_start(*rho_trend, 0.5, 1.0));
    starts.push_back(fixed_start(*rho_trend, 5.0, 10.0));
  }
  const int random = std::max(0, o.starts - static_cast<int>(starts.size()));
  for (int s = 0; s < random; ++s) {
    std::vector<double> p(np);
    p[0] = -bound + 2 * bound * (s + rng.uniform()) / random;
    for (std::size_t k = 0; k < d; ++k) p[1 + k] = log_uniform(lb[1 + k], ub[1 + k]);
    p[1 + d] = log_uniform(lb[1 + d], ub[1 + d]);
    p[2 + d] = log_uniform(lb[2 + d], std::max(lb[2 + d], std::log(1e-2)));
    starts.push_back(std::move(p));
  }
  for (auto& p : starts)
    for (unsigned i = 0; i < np; ++i) p[i] = std::clamp(p[i], lb[i], ub[i]);
  ProfileContext ctx{this, {}, -std::numeric_limits<double>::infinity()};
  for (auto& start : starts) {
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, np);
    nlopt_set_lower_bounds(opt, lb.data());
    nlopt_set_upper_bounds(opt, ub.data());
    nlopt_set_min_objective(opt, profile_objective, &ctx);
    nlopt_set_maxeval(opt, o.max_evaluations);
    nlopt_set_ftol_rel(opt, 1e-10);
    nlopt_set_xtol_rel(opt, 1e-8);
    double value = 0;
    nlopt_optimize(opt, start.data(), &value);  // the best point seen counts, whatever the code
    nlopt_destroy(opt);
  }
  if (ctx.best_p.empty()) throw std::runtime_error("CoKriging: the residual likelihood is never finite");
  rho_ = ctx.best_p[0];
  lml_ = ctx.best;
  double mean = 0;
  gp_log_likelihood(u_hi_, y_hi_ - rho_ * m_hi_, std::span<const double>(ctx.best_p).subspan(1), {},
                    true, &mean);
  // delta on raw residuals, with the fitted scaling: (r - mean * scale) / scale.
  delta_.set_data(x_hi, y_hi - rho_ * m_raw,
                  GpHyperparameters::from_log(std::span<const double>(ctx.best_p).subspan(1)),
                  OutputScaling{mean * scale_, scale_});
}

CoKriging CoKriging::conditioned(const Eigen::MatrixXd& x_extra,
                                 const Eigen::VectorXd& y_extra) const {
  const std::size_t d = dimension();
  if (static_cast<std::size_t>(x_extra.cols()) != d || x_extra.rows() != y_extra.size())
    throw std::invalid_argument("CoKriging: extra data of mismatched sizes");
  Eigen::VectorXd residual(y_extra.size());
  for (Eigen::Index i = 0; i < x_extra.rows(); ++i) {
    std::vector<double> x(d);
    for (std::size_t k = 0; k < d; ++k) x[k] = x_extra(i, k);
    residual(i) = y_extra(i) - rho_ * low_.predict(x).mean;
  }
  CoKriging c = *this;
  c.delta_ = delta_.conditioned(x_extra, residual);
  return c;
}

Prediction CoKriging::predict(std::span<const double> x, std::span<double> dmean,
                              std::span<double> dvariance) const {
  const std::size_t d = dimension();
  std::vector<double> ml(dmean.empty() ? 0 : d), md(dmean.empty() ? 0 : d);
  std::vector<double> vl(dvariance.empty() ? 0 : d), vd(dvariance.empty() ? 0 : d);
  const Prediction lo = low_.predict(x, ml, vl);
  const Prediction de = delta_.predict(x, md, vd);
  for (std::size_t k = 0; k < dmean.size(); ++k) dmean[k] = rho_ * ml[k] + md[k];
  for (std::size_t k = 0; k < dvariance.size(); ++k) dvariance[k] = rho_ * rho_ * vl[k] + vd[k];
  return {rho_ * lo.mean + de.mean, rho_ * rho_ * lo.variance + de.variance};
}

}  // namespace fgs::search
