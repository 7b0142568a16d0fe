// Field recovery: von Mises, octahedral shear strain (both definitions), volumetric strain.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "fem/fields.hpp"
#include "fem_test_util.hpp"

namespace fgs::fem {
namespace {

TEST(Fields, OctahedralShearTensorFormEqualsPrincipalForm) {
  for (int t = 0; t < 20; ++t) {
    const std::array<double, 6> e{1e-3 * std::sin(t + 1.0), 1e-3 * std::cos(2.0 * t), 5e-4 * std::sin(3.0 * t),
                                  4e-4 * std::cos(t + 0.5), -3e-4 * std::sin(0.3 * t), 2e-4 * std::cos(1.7 * t)};
    Eigen::Matrix3d m;
    m << e[0], e[5] / 2, e[4] / 2, e[5] / 2, e[1], e[3] / 2, e[4] / 2, e[3] / 2, e[2];
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m).eigenvalues();
    const double principal = 2.0 / 3.0 *
                             std::sqrt(std::pow(ev(0) - ev(1), 2) + std::pow(ev(1) - ev(2), 2) +
                                       std::pow(ev(2) - ev(0), 2));
    EXPECT_NEAR(octahedral_shear_strain(e, ShearStrainDefinition::kTensor), principal, 1e-12);
  }
}

TEST(Fields, OctahedralShearDefinitionsDifferOnlyInShear) {
  const std::array<double, 6> shear{0, 0, 0, 0, 0, 2e-3};  // engineering gamma_xy = 2e-3
  EXPECT_NEAR(octahedral_shear_strain(shear, ShearStrainDefinition::kTensor), 2.0 / 3.0 * std::sqrt(6.0) * 1e-3,
              1e-15);
  EXPECT_NEAR(octahedral_shear_strain(shear, ShearStrainDefinition::kEngineering),
              2.0 / 3.0 * std::sqrt(6.0) * 2e-3, 1e-15);
  const std::array<double, 6> normal{1e-3, -2e-4, 0, 0, 0, 0};
  EXPECT_DOUBLE_EQ(octahedral_shear_strain(normal, ShearStrainDefinition::kTensor),
                   octahedral_shear_strain(normal, ShearStrainDefinition::kEngineering));
}

TEST(Fields, VonMisesOfSimpleStates) {
  EXPECT_NEAR(von_mises({100, 0, 0, 0, 0, 0}), 100.0, 1e-12);
  EXPECT_NEAR(von_mises({0, 0, 0, 0, 0, 10}), 10.0 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(von_mises({-50, -50, -50, 0, 0, 0}), 0.0, 1e-12);  // hydrostatic
}

TEST(Fields, ElementFieldsFromUniformShearAndVoids) {
  ElasticProblem p = testing::box(3, 2, 2, 0.5, 200.0f, 0.25f);
  p.youngs_MPa[1] = 0.0f;
  const double gam = 1e-3;  // u_x = gamma * y: engineering shear gamma_xy
  std::vector<double> u(3 * num_nodes(p.grid), 0.0);
  for (std::size_t n = 0; n < num_nodes(p.grid); ++n) u[3 * n] = gam * testing::node_xyz(p, n)[1];
  const ElementFields f = element_fields(p, u, ShearStrainDefinition::kTensor);
  const double mu = 200.0 / 2.5;
  for (std::size_t e = 0; e < p.grid.size(); ++e) {
    if (e == 1) {
      EXPECT_EQ(f.von_mises_MPa[e], 0.0f);
      continue;
    }
    EXPECT_NEAR(f.von_mises_MPa[e], std::sqrt(3.0) * mu * gam, 1e-6);
    EXPECT_NEAR(f.octahedral_shear_strain[e], 2.0 / 3.0 * std::sqrt(6.0) * gam / 2, 1e-9);
    EXPECT_NEAR(f.volumetric_strain[e], 0.0, 1e-12);
  }
  EXPECT_THROW(element_fields(p, std::vector<double>(5)), std::invalid_argument);
}

}  // namespace
}  // namespace fgs::fem
