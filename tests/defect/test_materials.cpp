#include <gtest/gtest.h>

#include <cmath>

#include "defect/materials.hpp"
#include "defect_test_util.hpp"

using fgs::core::Grid3;
using namespace fgs::defect;

TEST(Materials, BiotCoefficientAndStorageFromTheConstituents) {
  const DefectSpec s = test::coarse_spec();
  const SiteMaterial& gr = s.materials.granulation;
  // K_drained = 0.2 / (3 (1 - 0.334)) = 0.1001 MPa; alpha = 1 - K_dr / 2300.
  const double k_dr = 0.2 / (3.0 * (1.0 - 2.0 * 0.167));
  EXPECT_NEAR(biot_alpha(gr), 1.0 - k_dr / 2300.0, 1e-15);
  EXPECT_NEAR(storage_per_MPa(gr), 0.8 / 2300.0 + (biot_alpha(gr) - 0.8) / 2300.0, 1e-15);
  // Table 1 cortical bone: K_drained = 17000 / 1.2 = 14167 > K_grain 13920, so alpha clamps to 0.
  EXPECT_EQ(biot_alpha(s.materials.cortical_bone), 0.0);
  EXPECT_NEAR(storage_per_MPa(s.materials.cortical_bone), 0.04 / 2300.0 - 0.04 / 13920.0, 1e-15);
  // Immature bone: 1000 / 1.2 = 833.3 MPa against 13940.
  EXPECT_NEAR(biot_alpha(s.materials.immature_bone), 1.0 - (1000.0 / 1.2) / 13940.0, 1e-12);
  // Solids carry no fluid.
  EXPECT_EQ(biot_alpha(s.materials.titanium), 0.0);
  EXPECT_EQ(storage_per_MPa(s.materials.steel), 0.0);
}

TEST(Materials, BlockAverageIsTheRuleOfMixtures) {
  const DefectSpec s = test::coarse_spec();
  const std::vector<SiteMaterial> table{SiteMaterial{}, s.materials.granulation, s.materials.titanium,
                                        s.materials.mature_bone};
  // 4 x 2 x 2 sites, factor 2: two elements. Element 0: 4 granulation, 2 titanium, 2 void.
  // Element 1: all mature bone.
  Grid3 lattice{4, 2, 2, 0.1, {0, 0, 0}};
  std::vector<std::uint8_t> id(lattice.size(), 3);
  int n = 0;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) id[lattice.index(i, j, k)] = std::uint8_t(n < 4 ? 1 : n < 6 ? 2 : 0), ++n;
  const ElementProperties p = block_average(lattice, id, table, 2);
  ASSERT_EQ(p.grid.nx, 2);
  ASSERT_EQ(p.youngs_MPa.size(), 2u);
  EXPECT_NEAR(p.grid.h, 0.2, 1e-15);
  const auto& gr = s.materials.granulation;
  const auto& ti = s.materials.titanium;
  EXPECT_NEAR(p.youngs_MPa[0], (4 * gr.youngs_MPa + 2 * ti.youngs_MPa) / 8.0, 1e-3);
  EXPECT_NEAR(p.filled_fraction[0], 0.75, 1e-7);
  EXPECT_NEAR(p.poisson[0], (4 * gr.poisson + 2 * ti.poisson) / 6.0, 1e-6);
  EXPECT_NEAR(p.permeability_mm4_per_Ns[0], 4 * gr.permeability_mm4_per_Ns / 6.0, 1e-9);
  EXPECT_NEAR(p.porosity[0], 4 * 0.8 / 6.0, 1e-6);
  EXPECT_NEAR(p.biot_alpha[0], 4 * biot_alpha(gr) / 6.0, 1e-6);
  EXPECT_NEAR(p.storage_per_MPa[0], 4 * storage_per_MPa(gr) / 6.0, 1e-9);
  const auto& mb = s.materials.mature_bone;
  EXPECT_FLOAT_EQ(p.youngs_MPa[1], float(mb.youngs_MPa));
  EXPECT_FLOAT_EQ(p.permeability_mm4_per_Ns[1], float(mb.permeability_mm4_per_Ns));
  EXPECT_FLOAT_EQ(p.biot_alpha[1], float(biot_alpha(mb)));
  EXPECT_FLOAT_EQ(p.filled_fraction[1], 1.0f);
  // Errors: a factor that does not tile, an id outside the table, a wrong size.
  EXPECT_THROW(block_average(lattice, id, table, 3), std::invalid_argument);
  id[0] = 9;
  EXPECT_THROW(block_average(lattice, id, table, 2), std::invalid_argument);
  EXPECT_THROW(block_average(lattice, std::span<const std::uint8_t>(id.data(), 5), table, 2), std::invalid_argument);
}

TEST(Materials, LabelTableAndFractionsOnTheDefectModel) {
  const DefectSpec s = test::coarse_spec(0.5);
  const DefectModel m = build_defect(s, test::disk_scaffold(10.5, 30.0));
  const auto table = label_materials(s.materials);
  ASSERT_EQ(table.size(), 8u);
  EXPECT_EQ(table[std::size_t(fgs::core::Label::kScaffold)].youngs_MPa, 104000.0);
  EXPECT_EQ(table[std::size_t(fgs::core::Label::kScrew)].youngs_MPa, 200000.0);
  EXPECT_EQ(table[std::size_t(fgs::core::Label::kPore)].youngs_MPa, 0.2);
  EXPECT_EQ(table[std::size_t(fgs::core::Label::kVoid)].youngs_MPa, 0.0);
  const ElementProperties p = block_average(m.lattice, m.labels, table, 2);
  const auto frac = label_fraction(m.lattice, m.labels, 2, std::uint8_t(fgs::core::Label::kScaffold));
  ASSERT_EQ(frac.size(), p.grid.size());
  // Scaffold volume is conserved by the block average, and total stiffness (sum of E) too.
  double fsum = 0, e_elements = 0, e_sites = 0;
  for (float f : frac) fsum += f;
  const auto counts = m.label_counts();
  EXPECT_NEAR(fsum * 8.0, double(counts[std::size_t(fgs::core::Label::kScaffold)]), 1e-3 * fsum * 8.0);
  for (float e : p.youngs_MPa) e_elements += e;
  for (auto l : m.labels) e_sites += table[l].youngs_MPa;
  EXPECT_NEAR(e_elements * 8.0, e_sites, 1e-5 * e_sites);
}
