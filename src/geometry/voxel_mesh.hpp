#pragma once
/// Closed triangle surfaces of voxel sets, for printing (STL). The set is first made well-composed
/// (no two solid voxels touching only along an edge or at a corner, and likewise for the empty space)
/// by filling the fewest empty voxels of each critical 2x2x2 block, so that the boundary faces form a
/// 2-manifold: every edge is shared by exactly two triangles. The enclosed volume equals the volume of
/// the (filled) voxel set exactly.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/grid.hpp"

namespace fgs::geometry {

/// Triangles with corners on the voxel lattice: corner (i, j, k) is the point origin + h (i, j, k)
/// of the grid (cell (i, j, k) spans corners i..i+1, j..j+1, k..k+1). Outward orientation
/// (counter-clockwise seen from outside).
struct VoxelMesh {
  core::Grid3 grid;                                    ///< the grid the corners refer to
  std::vector<std::array<std::int32_t, 9>> triangles;  ///< (i0 j0 k0 i1 j1 k1 i2 j2 k2) per triangle
  std::size_t solid_voxels = 0;   ///< voxels enclosed (after filling)
  std::size_t filled_voxels = 0;  ///< empty voxels turned solid to remove edge / corner contacts
  /// Enclosed volume [mm^3] = solid_voxels * h^3.
  double volume_mm3() const { return double(solid_voxels) * grid.cell_volume(); }
};

/// Mesh the cells of `grid` whose label equals `solid_label` (labels: grid.size(), x fastest).
/// Deterministic; the triangle order does not depend on the thread count.
VoxelMesh mesh_voxels(const core::Grid3& grid, std::span<const std::uint8_t> labels,
                      std::uint8_t solid_label);

/// True if the 2x2x2 block with solid bits `mask` (bit dx + 2 dy + 4 dz) is well-composed: its solid
/// and its empty voxels each form one face-connected group (or none).
bool block_well_composed(unsigned mask);

}  // namespace fgs::geometry
