// Voxel surface meshes: 2-manifold (every edge in exactly two triangles, consistently oriented) and
// enclosing exactly the voxel volume, including edge- and corner-touching voxels.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <tuple>

#include "core/rng.hpp"
#include "geometry/lattice.hpp"
#include "geometry/voxel_mesh.hpp"

using namespace fgs;
using namespace fgs::geometry;

namespace {

using Corner = std::tuple<int, int, int>;

/// Checks: each directed edge once, each undirected edge exactly twice; returns the enclosed volume
/// in voxel units (divergence theorem on integer corners).
double check_manifold(const VoxelMesh& m) {
  std::map<std::pair<Corner, Corner>, int> directed;
  long long six_volume = 0;
  for (const auto& t : m.triangles) {
    const Corner c[3] = {{t[0], t[1], t[2]}, {t[3], t[4], t[5]}, {t[6], t[7], t[8]}};
    for (int e = 0; e < 3; ++e) ++directed[{c[e], c[(e + 1) % 3]}];
    const long long ax = t[0], ay = t[1], az = t[2], bx = t[3], by = t[4], bz = t[5], cx = t[6], cy = t[7], cz = t[8];
    six_volume += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
  }
  for (const auto& [edge, n] : directed) {
    EXPECT_EQ(n, 1) << "directed edge used " << n << " times";
    const auto rev = directed.find({edge.second, edge.first});
    EXPECT_TRUE(rev != directed.end() && rev->second == 1) << "edge without its twin";
  }
  return double(six_volume) / 6.0;
}

std::vector<std::uint8_t> random_voxels(const core::Grid3& g, double density, std::uint64_t seed) {
  core::Rng rng(seed, 0);
  std::vector<std::uint8_t> v(g.size());
  for (auto& x : v) x = rng.uniform() < density ? 2 : 1;
  return v;
}

}  // namespace

TEST(VoxelMesh, WellComposedTable) {
  EXPECT_TRUE(block_well_composed(0x00));
  EXPECT_TRUE(block_well_composed(0xFF));
  EXPECT_TRUE(block_well_composed(0x01));            // one voxel
  EXPECT_TRUE(block_well_composed(0x03));            // two face neighbours
  EXPECT_FALSE(block_well_composed(0x01 | 0x08));    // edge contact (000, 110)
  EXPECT_FALSE(block_well_composed(0x01 | 0x80));    // corner contact (000, 111)
  EXPECT_FALSE(block_well_composed(0xFF & ~(0x01 | 0x08)));  // the same for the empty space
  int good = 0;
  for (unsigned m = 0; m < 256; ++m) good += block_well_composed(m);
  EXPECT_GT(good, 100);
  EXPECT_LT(good, 256);
}

TEST(VoxelMesh, SingleVoxelAndDiagonalPairs) {
  core::Grid3 g{3, 3, 3, 0.5, {0.0, 0.0, 0.0}};
  std::vector<std::uint8_t> v(g.size(), 0);
  v[g.index(1, 1, 1)] = 2;
  auto m = mesh_voxels(g, v, 2);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(check_manifold(m), 1.0);
  EXPECT_DOUBLE_EQ(m.volume_mm3(), 0.125);
  // Edge contact and corner contact: filled to a manifold, volume still equal to the voxel count.
  for (auto other : {g.index(2, 2, 1), g.index(2, 2, 2), g.index(0, 2, 2)}) {
    std::vector<std::uint8_t> w(v);
    w[other] = 2;
    m = mesh_voxels(g, w, 2);
    EXPECT_GT(m.filled_voxels, 0u);
    EXPECT_EQ(check_manifold(m), double(m.solid_voxels));
    EXPECT_EQ(m.solid_voxels, 2 + m.filled_voxels);
  }
}

TEST(VoxelMesh, RandomSetsAreClosedManifolds) {
  core::Grid3 g{14, 11, 9, 0.1, {-0.7, -0.55, 0.0}};
  for (double density : {0.1, 0.3, 0.5, 0.7, 0.9})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const auto v = random_voxels(g, density, seed);
      std::size_t solid = 0;
      for (auto x : v) solid += x == 2;
      const auto m = mesh_voxels(g, v, 2);
      EXPECT_EQ(m.solid_voxels, solid + m.filled_voxels);
      EXPECT_EQ(check_manifold(m), double(m.solid_voxels)) << "density " << density << " seed " << seed;
      EXPECT_NEAR(m.volume_mm3(), double(m.solid_voxels) * 1e-3, 1e-12);
    }
}

TEST(VoxelMesh, LatticeScaffoldIsWatertightWithTheVoxelVolume) {
  Design d;
  d.envelope = {5.0, 4.0, 0.0};
  d.profile.family = ProfileFamily::kAxial;
  d.profile.axial = {Shape::kCosine, 0.5, 1.2, 2.0, {}, {}};
  d.lattice = {LatticeType::kCubicRound, Grading::kStrut, 1.7, 0.5, 0.0};
  const auto s = prepare(d);
  const auto g = scaffold_grid(s, 0.1);
  std::vector<std::uint8_t> v(g.size(), 0);
  voxelize(s, g, v);
  const auto counts = count_labels(v);
  const auto m = mesh_voxels(g, v, std::uint8_t(core::Label::kScaffold));
  EXPECT_EQ(m.solid_voxels, counts.scaffold + m.filled_voxels);
  EXPECT_LT(double(m.filled_voxels), 0.01 * double(counts.scaffold));
  EXPECT_EQ(check_manifold(m), double(m.solid_voxels));
  // Same input, same triangles.
  const auto again = mesh_voxels(g, v, std::uint8_t(core::Label::kScaffold));
  EXPECT_EQ(again.triangles, m.triangles);
}
