// Element-level checks of the trilinear hexahedron.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "fem/hex8.hpp"

namespace fgs::fem::hex8 {
namespace {

// The 6 rigid-body modes of a cube of edge h, as 24 x 6 columns.
Eigen::Matrix<double, 24, 6> rigid_modes(double h) {
  Eigen::Matrix<double, 24, 6> r = Eigen::Matrix<double, 24, 6>::Zero();
  for (int a = 0; a < kNodes; ++a) {
    const auto c = corner(a);
    const double x = c[0] * h, y = c[1] * h, z = c[2] * h;
    for (int d = 0; d < 3; ++d) r(3 * a + d, d) = 1.0;
    r(3 * a + 1, 3) = -z, r(3 * a + 2, 3) = y;  // rotation about x
    r(3 * a + 0, 4) = z, r(3 * a + 2, 4) = -x;  // about y
    r(3 * a + 0, 5) = -y, r(3 * a + 1, 5) = x;  // about z
  }
  return r;
}

TEST(Hex8, ShapeFunctionsPartitionUnityAndInterpolateLinearFields) {
  const double h = 0.3;
  for (int g = 0; g < kGauss; ++g) {
    const auto xi = gauss_point(g);
    EXPECT_NEAR(shape_values(xi).sum(), 1.0, 1e-14);
    const Gradients gr = gradients(xi, h);
    // Gradients of x, y, z reproduced: sum_a x_a grad N_a = e_x.
    for (int d = 0; d < 3; ++d) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int a = 0; a < kNodes; ++a) s += corner(a)[d] * h * gr.col(a);
      for (int e = 0; e < 3; ++e) EXPECT_NEAR(s(e), d == e ? 1.0 : 0.0, 1e-13);
      EXPECT_NEAR(gr.row(d).sum(), 0.0, 1e-13);
    }
  }
}

TEST(Hex8, StiffnessSymmetricPsdWithSixRigidModesAndScalesAsEh) {
  const double e = 104000.0, nu = 0.3, h = 0.25;
  const Matrix24 k = stiffness(e, nu, h);
  EXPECT_LT((k - k.transpose()).norm(), 1e-12 * k.norm());
  const double kn = k.norm();
  EXPECT_LT((k * rigid_modes(h)).norm(), 1e-12 * kn * h);
  Eigen::SelfAdjointEigenSolver<Matrix24> eig(k);
  const auto ev = eig.eigenvalues();
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(ev(i)), 1e-10 * ev(23));
  EXPECT_GT(ev(6), 1e-3 * ev(23));  // no spurious zero-energy mode under full integration
  // Scaling: Ke(2E, nu, 3h) = 6 Ke(E, nu, h).
  EXPECT_LT((stiffness(2 * e, nu, 3 * h) - 6.0 * k).norm(), 1e-12 * 6 * kn);
}

TEST(Hex8, StiffnessReproducesUniformStressEnergy) {
  // Uniform strain eps: u_e^T Ke u_e = eps^T D eps * h^3 exactly.
  const double e = 17000.0, nu = 0.3, h = 0.5;
  Eigen::Matrix<double, 6, 1> eps;
  eps << 1e-3, -2e-4, 5e-4, 3e-4, -1e-4, 2e-4;  // Voigt, engineering shear
  Vector24 u;
  for (int a = 0; a < kNodes; ++a) {
    const auto c = corner(a);
    const double x = c[0] * h, y = c[1] * h, z = c[2] * h;
    u(3 * a + 0) = eps(0) * x + 0.5 * eps(5) * y + 0.5 * eps(4) * z;
    u(3 * a + 1) = 0.5 * eps(5) * x + eps(1) * y + 0.5 * eps(3) * z;
    u(3 * a + 2) = 0.5 * eps(4) * x + 0.5 * eps(3) * y + eps(2) * z;
  }
  const double energy = u.dot(stiffness(e, nu, h) * u);
  const double exact = eps.dot(elasticity_matrix(e, nu) * eps) * h * h * h;
  EXPECT_NEAR(energy, exact, 1e-12 * exact);
  const BMatrix b = strain_displacement(centre_gradients(h));
  EXPECT_LT((b * u - eps).norm(), 1e-15);
}

TEST(Hex8, CouplingLaplacianAndMassIdentities) {
  const double h = 0.2;
  const Vector24 q = divergence_vector(h);
  const Matrix24x8 qm = coupling_matrix(h);
  EXPECT_LT((qm.rowwise().sum() - q).norm(), 1e-15);
  // A uniform expansion u = x gives volume change 3 h^3 (div u = 3).
  Vector24 u;
  for (int a = 0; a < kNodes; ++a)
    for (int c = 0; c < 3; ++c) u(3 * a + c) = corner(a)[c] * h;
  EXPECT_NEAR(q.dot(u), 3 * h * h * h, 1e-15);
  const Matrix8 l = laplacian(h), m = mass(h);
  EXPECT_LT(l.rowwise().sum().norm(), 1e-14);  // constants in the null space
  EXPECT_NEAR(m.sum(), h * h * h, 1e-15);
  // Known 1D-product values: M_00 = h^3/27, L_00 = h/3.
  EXPECT_NEAR(m(0, 0), h * h * h / 27.0, 1e-16);
  EXPECT_NEAR(l(0, 0), h / 3.0, 1e-14);
}

}  // namespace
}  // namespace fgs::fem::hex8
