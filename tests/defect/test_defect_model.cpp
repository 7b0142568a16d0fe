#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "defect/defect_model.hpp"
#include "defect_test_util.hpp"

using fgs::core::Label;
using namespace fgs::defect;

namespace {
Label label_at(const DefectModel& m, double x, double y, double z) {
  const auto& g = m.lattice;
  const int i = int(std::floor((x - g.origin[0]) / g.h));
  const int j = int(std::floor((y - g.origin[1]) / g.h));
  const int k = int(std::floor((z - g.origin[2]) / g.h));
  return Label(m.labels[g.index(i, j, k)]);
}
constexpr double kPi = 3.14159265358979323846;
}  // namespace

TEST(DefectModel, RegionsSitWhereTheSpecPutsThem) {
  const DefectSpec s = test::coarse_spec(0.25);
  const DefectModel m = build_defect(s, test::disk_scaffold(10.5, 30.0));
  const auto& g = m.lattice;
  // Layout along z: 20 mm distal, 30 mm defect, 20 mm proximal, 0.25 mm sites.
  EXPECT_EQ(m.distal_end_k, 0);
  EXPECT_EQ(m.defect_k0, 80);
  EXPECT_EQ(m.defect_k1, 200);
  EXPECT_EQ(m.proximal_end_k, 280);
  EXPECT_DOUBLE_EQ(m.proximal_face_z_mm(), 70.0);
  EXPECT_EQ(g.nx % 4, 0);
  EXPECT_EQ(g.ny % 4, 0);
  EXPECT_EQ(g.nz % 4, 0);
  // The bone axis is a site boundary that is also a boundary of 4-site blocks.
  EXPECT_NEAR(std::remainder(g.origin[0], 4 * g.h), 0.0, 1e-12);
  EXPECT_NEAR(std::remainder(g.origin[1], 4 * g.h), 0.0, 1e-12);
  // The lattice holds the plate (outer face at x = -15.5) and the callus (r = 12.5) with the margin.
  EXPECT_LE(g.origin[0], -16.5);
  EXPECT_GE(g.origin[0] + g.nx * g.h, 13.5);
  EXPECT_GE(g.origin[1] + g.ny * g.h, 13.5);

  EXPECT_EQ(label_at(m, 9.0, 0.3, 5.0), Label::kCortical);      // distal cortex
  EXPECT_EQ(label_at(m, 0.3, -9.0, 65.0), Label::kCortical);    // proximal cortex
  EXPECT_EQ(label_at(m, 2.0, 3.0, 10.0), Label::kMarrow);       // canal
  EXPECT_EQ(label_at(m, 11.0, 3.0, 10.0), Label::kVoid);        // outside the bone, beside a segment
  EXPECT_EQ(label_at(m, 11.5, 0.3, 35.0), Label::kCallus);      // sleeve around the scaffold
  EXPECT_EQ(label_at(m, 13.0, 0.3, 35.0), Label::kVoid);        // beyond the callus
  EXPECT_EQ(label_at(m, 2.0, 1.0, 20.0 + 0.5), Label::kScaffold);  // a disk (scaffold z in [0, 1))
  EXPECT_EQ(label_at(m, 2.0, 1.0, 20.0 + 2.0), Label::kPore);
  EXPECT_EQ(label_at(m, 10.0, 0.3, 20.0 + 2.0), Label::kScaffold);  // the rim
  EXPECT_EQ(label_at(m, -13.5, 4.0, 35.0), Label::kPlate);      // plate spans x in [-15.5, -11.5]
  EXPECT_EQ(label_at(m, -13.5, 4.0, 3.0), Label::kVoid);        // plate is 60 mm long: z in [5, 65]
  EXPECT_EQ(label_at(m, -13.5, 7.0, 35.0), Label::kVoid);       // plate is 12 mm wide
  // Screws at 4 and 11 mm from each defect edge, through plate, both cortices and the canal.
  for (double z : {20.0 - 4.0, 20.0 - 11.0, 50.0 + 4.0, 50.0 + 11.0})
    for (double x : {-14.0, -9.5, 0.1, 9.5}) EXPECT_EQ(label_at(m, x, 0.1, z + 0.1), Label::kScrew) << x << " " << z;
  EXPECT_EQ(label_at(m, 11.0, 0.1, 16.1), Label::kVoid);  // the tip stops at the far cortex surface

  // Volumes against the analytic ones (stair-step error only).
  const auto n = m.label_counts();
  const double v = g.cell_volume();
  const double screw_in_cortex = 4 * 2 * 3.0 * kPi * 1.75 * 1.75;  // 4 screws x 2 cortices x 3 mm wall
  const double cortical = kPi * (10.5 * 10.5 - 7.5 * 7.5) * 40.0 - screw_in_cortex;
  EXPECT_NEAR(n[std::size_t(Label::kCortical)] * v, cortical, 0.02 * cortical);
  const double envelope = kPi * 10.5 * 10.5 * 30.0;
  EXPECT_NEAR((n[std::size_t(Label::kScaffold)] + n[std::size_t(Label::kPore)]) * v, envelope, 0.02 * envelope);
  // The plate (inner face x = -11.5) cuts a circular segment off the sleeve (outer radius 12.5).
  const double segment = 12.5 * 12.5 * std::acos(11.5 / 12.5) - 11.5 * std::sqrt(12.5 * 12.5 - 11.5 * 11.5);
  const double sleeve = (kPi * (12.5 * 12.5 - 10.5 * 10.5) - segment) * 30.0;
  EXPECT_NEAR(n[std::size_t(Label::kCallus)] * v, sleeve, 0.03 * sleeve);
  const double plate = 12.0 * 4.0 * 60.0 - 4 * 4.0 * kPi * 1.75 * 1.75;
  EXPECT_NEAR(n[std::size_t(Label::kPlate)] * v, plate, 0.03 * plate);
  // Layers above the proximal end are void padding.
  for (int k = m.proximal_end_k; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) ASSERT_EQ(m.labels[g.index(i, j, k)], 0);
}

TEST(DefectModel, VoxelizerSeesTheScaffoldFrameAndMayWriteOnlyScaffoldOrPore) {
  DefectSpec s = test::coarse_spec(0.5);
  s.scaffold_height_mm = 20.0;
  s.scaffold_offset_mm = 5.0;
  s.scaffold_diameter_mm = 16.0;
  fgs::core::Grid3 seen;
  const DefectModel m = build_defect(s, [&](const fgs::core::Grid3& g, std::span<std::uint8_t> l) {
    seen = g;
    EXPECT_EQ(l.size(), g.size());
    for (auto v : l) EXPECT_EQ(v, 0);
    test::disk_scaffold(8.0, 20.0)(g, l);
  });
  EXPECT_DOUBLE_EQ(seen.origin[2], 0.0);
  EXPECT_DOUBLE_EQ(seen.h, 0.5);
  EXPECT_NEAR(seen.nz * seen.h, 20.0, 1e-12);
  EXPECT_LE(seen.origin[0], -8.0);
  EXPECT_GE(seen.origin[0] + seen.nx * seen.h, 8.0);
  EXPECT_DOUBLE_EQ(m.scaffold_origin_mm[2], 25.0);
  EXPECT_EQ(m.scaffold_box.lo[2], 50);
  EXPECT_EQ(m.scaffold_box.hi[2], 90);
  // Between the distal bone end (z = 20) and the scaffold (z = 25): callus.
  const auto& g = m.lattice;
  const int i = int((2.0 - g.origin[0]) / g.h), j = int((1.0 - g.origin[1]) / g.h);
  EXPECT_EQ(Label(m.labels[g.index(i, j, 45)]), Label::kCallus);
  EXPECT_EQ(Label(m.labels[g.index(i, j, 51)]), Label::kScaffold);
  // Any other label from the voxelizer is a programming error.
  EXPECT_THROW(build_defect(s, [](const fgs::core::Grid3&, std::span<std::uint8_t> l) { l[0] = 4; }),
               std::invalid_argument);
  // Without a scaffold the defect is all callus inside the callus radius.
  const DefectModel empty = build_defect(s, nullptr);
  EXPECT_EQ(empty.label_counts()[std::size_t(Label::kScaffold)], 0u);
  EXPECT_GT(empty.label_counts()[std::size_t(Label::kCallus)], m.label_counts()[std::size_t(Label::kCallus)]);
}

TEST(DefectModel, InconsistentSpecsAreRejectedByKey) {
  auto key_of = [](DefectSpec s) {
    try {
      build_defect(s, nullptr);
    } catch (const fgs::core::InputError& e) {
      return e.key();
    }
    return std::string();
  };
  DefectSpec s = test::coarse_spec();
  EXPECT_EQ(key_of(s), "");
  s.scaffold_offset_mm = 1.0;
  EXPECT_EQ(key_of(s), "scaffold.height_mm");
  s = test::coarse_spec();
  s.bone_inner_diameter_mm = 22;
  EXPECT_EQ(key_of(s), "bone.inner_diameter_mm");
  s = test::coarse_spec();
  s.screws.positions_mm = {4.0, 14.0};
  EXPECT_EQ(key_of(s), "screws.positions_mm[1]");  // beyond the plate's reach (15 mm - radius)
  s = test::coarse_spec();
  s.screws.positions_mm = {4.0};
  EXPECT_EQ(key_of(s), "screws.positions_mm");
  s = test::coarse_spec();
  s.mesh.fe_factor = 3;  // does not divide grid_multiple 4
  EXPECT_EQ(key_of(s), "mesh.fe_factor");
  s = test::coarse_spec();
  s.materials.cartilage.poisson = 0.5;
  EXPECT_EQ(key_of(s), "materials.cartilage.poisson");
  s = test::coarse_spec();
  s.plate.length_mm = 80;
  EXPECT_EQ(key_of(s), "plate.length_mm");
}

TEST(DefectModel, DefaultLatticeFitsInModestMemory) {
  // The 0.1 mm lattice of the default case: one byte per site.
  DefectSpec s = test::coarse_spec(0.1);
  s.mesh.grid_multiple = 20;
  s.mesh.fe_factor = 5;
  const DefectModel m = build_defect(s, test::disk_scaffold(10.5, 30.0));
  EXPECT_EQ(m.lattice.nx, 320);
  EXPECT_EQ(m.lattice.ny, 280);
  EXPECT_EQ(m.lattice.nz, 700);
  EXPECT_EQ(m.labels.size(), m.lattice.size());
  EXPECT_LT(m.labels.size(), 70'000'000u);
  EXPECT_EQ(m.proximal_end_k, 700);
}
