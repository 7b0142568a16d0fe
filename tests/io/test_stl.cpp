// Binary STL: layout, coordinates in mm and watertightness by coordinates.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <map>

#include "geometry/lattice.hpp"
#include "geometry/voxel_mesh.hpp"
#include "io/stl.hpp"

using namespace fgs;

TEST(Stl, LayoutAndWatertightByCoordinates) {
  geometry::Design d;
  d.envelope = {4.0, 3.0, 0.0};
  d.profile.pore_mm = 0.8;
  d.lattice.cell_mm = 1.6;
  const auto s = geometry::prepare(d);
  const auto g = geometry::scaffold_grid(s, 0.1);
  std::vector<std::uint8_t> labels(g.size(), 0);
  geometry::voxelize(s, g, labels);
  const auto mesh = geometry::mesh_voxels(g, labels, std::uint8_t(core::Label::kScaffold));
  const std::string stl = io::encode_stl(mesh, "test part");
  ASSERT_EQ(stl.size(), 84 + 50 * mesh.triangles.size());
  EXPECT_EQ(stl.substr(0, 9), "test part");
  std::uint32_t n = 0;
  std::memcpy(&n, stl.data() + 80, 4);
  EXPECT_EQ(n, mesh.triangles.size());
  // Edges keyed by float coordinates: every undirected edge in exactly two facets; enclosed volume.
  std::map<std::array<float, 6>, int> edges;
  double volume = 0.0;
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::uint32_t t = 0; t < n; ++t) {
    float f[12];
    std::memcpy(f, stl.data() + 84 + 50 * std::size_t(t), 48);
    const float* v = f + 3;
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], v[3 * c + a]);
        hi[a] = std::max(hi[a], v[3 * c + a]);
      }
    for (int e = 0; e < 3; ++e) {
      const float* p = v + 3 * e;
      const float* q = v + 3 * ((e + 1) % 3);
      std::array<float, 6> key{p[0], p[1], p[2], q[0], q[1], q[2]};
      if (std::lexicographical_compare(q, q + 3, p, p + 3)) key = {q[0], q[1], q[2], p[0], p[1], p[2]};
      ++edges[key];
    }
    volume += (double(v[0]) * (double(v[4]) * v[8] - double(v[5]) * v[7]) -
               double(v[1]) * (double(v[3]) * v[8] - double(v[5]) * v[6]) +
               double(v[2]) * (double(v[3]) * v[7] - double(v[4]) * v[6])) / 6.0;
    // The stored normal is the unit normal of the counter-clockwise corners.
    EXPECT_NEAR(f[0] * f[0] + f[1] * f[1] + f[2] * f[2], 1.0f, 1e-5f);
  }
  for (const auto& [key, count] : edges) EXPECT_EQ(count, 2);
  EXPECT_NEAR(volume, mesh.volume_mm3(), 1e-6 * mesh.volume_mm3());
  // Coordinates are in the scaffold frame [mm]: within the envelope's bounding box.
  EXPECT_GE(lo[0], -2.0f - 1e-4f);
  EXPECT_LE(hi[0], 2.0f + 1e-4f);
  EXPECT_GE(lo[2], -1e-4f);
  EXPECT_LE(hi[2], 3.0f + 1e-4f);
  EXPECT_THROW(io::encode_stl(mesh, "solid x"), std::invalid_argument);
}
