#include "fem/hex8.hpp"

#include <cmath>

namespace fgs::fem::hex8 {
namespace {

// Reference gradients (per unit reference length) at xi: 3 x 8.
Gradients reference_gradients(const std::array<double, 3>& xi) {
  Gradients g;
  for (int a = 0; a < kNodes; ++a) {
    const auto c = corner(a);
    double f[3], df[3];
    for (int d = 0; d < 3; ++d) {
      f[d] = c[d] ? xi[d] : 1.0 - xi[d];
      df[d] = c[d] ? 1.0 : -1.0;
    }
    g(0, a) = df[0] * f[1] * f[2];
    g(1, a) = f[0] * df[1] * f[2];
    g(2, a) = f[0] * f[1] * df[2];
  }
  return g;
}

Matrix24 integrate_unit(const Matrix6& d) {
  Matrix24 k = Matrix24::Zero();
  for (int g = 0; g < kGauss; ++g) {
    const BMatrix b = strain_displacement(reference_gradients(gauss_point(g)));
    k.noalias() += kGaussWeight * b.transpose() * d * b;
  }
  return 0.5 * (k + k.transpose());  // exact symmetry
}

}  // namespace

std::array<double, 3> gauss_point(int g) {
  const double lo = 0.5 - 0.5 / std::sqrt(3.0), hi = 0.5 + 0.5 / std::sqrt(3.0);
  const auto c = corner(g);
  return {c[0] ? hi : lo, c[1] ? hi : lo, c[2] ? hi : lo};
}

Vector8 shape_values(const std::array<double, 3>& xi) {
  Vector8 n;
  for (int a = 0; a < kNodes; ++a) {
    const auto c = corner(a);
    double v = 1.0;
    for (int d = 0; d < 3; ++d) v *= c[d] ? xi[d] : 1.0 - xi[d];
    n(a) = v;
  }
  return n;
}

Gradients gradients(const std::array<double, 3>& xi, double h) { return reference_gradients(xi) / h; }

Gradients centre_gradients(double h) { return gradients(kCentre, h); }

BMatrix strain_displacement(const Gradients& grad) {
  BMatrix b = BMatrix::Zero();
  for (int a = 0; a < kNodes; ++a) {
    const double gx = grad(0, a), gy = grad(1, a), gz = grad(2, a);
    const int c = 3 * a;
    b(0, c) = gx;
    b(1, c + 1) = gy;
    b(2, c + 2) = gz;
    b(3, c + 1) = gz;  // yz
    b(3, c + 2) = gy;
    b(4, c) = gz;  // xz
    b(4, c + 2) = gx;
    b(5, c) = gy;  // xy
    b(5, c + 1) = gx;
  }
  return b;
}

Matrix6 elasticity_matrix(double youngs_MPa, double poisson) {
  const double lam = lame_lambda(youngs_MPa, poisson), mu = lame_mu(youngs_MPa, poisson);
  Matrix6 d = Matrix6::Zero();
  d.topLeftCorner<3, 3>().setConstant(lam);
  for (int i = 0; i < 3; ++i) d(i, i) += 2.0 * mu;
  for (int i = 3; i < 6; ++i) d(i, i) = mu;
  return d;
}

const Matrix24& unit_lambda_stiffness() {
  static const Matrix24 k = [] {
    Matrix6 d = Matrix6::Zero();
    d.topLeftCorner<3, 3>().setOnes();
    return integrate_unit(d);
  }();
  return k;
}

const Matrix24& unit_mu_stiffness() {
  static const Matrix24 k = [] {
    Matrix6 d = Matrix6::Zero();
    for (int i = 0; i < 3; ++i) d(i, i) = 2.0;
    for (int i = 3; i < 6; ++i) d(i, i) = 1.0;
    return integrate_unit(d);
  }();
  return k;
}

Matrix24 stiffness(double youngs_MPa, double poisson, double h) {
  return h * (lame_lambda(youngs_MPa, poisson) * unit_lambda_stiffness() +
              lame_mu(youngs_MPa, poisson) * unit_mu_stiffness());
}

Vector24 divergence_vector(double h) {
  Vector24 q = Vector24::Zero();
  for (int g = 0; g < kGauss; ++g) {
    const Gradients gr = reference_gradients(gauss_point(g));
    for (int a = 0; a < kNodes; ++a)
      for (int c = 0; c < 3; ++c) q(3 * a + c) += kGaussWeight * gr(c, a);
  }
  return h * h * q;
}

Matrix24x8 coupling_matrix(double h) {
  Matrix24x8 q = Matrix24x8::Zero();
  for (int g = 0; g < kGauss; ++g) {
    const auto xi = gauss_point(g);
    const Gradients gr = reference_gradients(xi);
    const Vector8 n = shape_values(xi);
    for (int a = 0; a < kNodes; ++a)
      for (int c = 0; c < 3; ++c)
        for (int b = 0; b < kNodes; ++b) q(3 * a + c, b) += kGaussWeight * gr(c, a) * n(b);
  }
  return h * h * q;
}

Matrix8 laplacian(double h) {
  Matrix8 l = Matrix8::Zero();
  for (int g = 0; g < kGauss; ++g) {
    const Gradients gr = reference_gradients(gauss_point(g));
    l.noalias() += kGaussWeight * gr.transpose() * gr;
  }
  return h * l;
}

Matrix8 mass(double h) {
  Matrix8 m = Matrix8::Zero();
  for (int g = 0; g < kGauss; ++g) {
    const Vector8 n = shape_values(gauss_point(g));
    m.noalias() += kGaussWeight * n * n.transpose();
  }
  return h * h * h * m;
}

}  // namespace fgs::fem::hex8
