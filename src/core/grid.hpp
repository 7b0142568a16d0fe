#pragma once
/// Regular voxel grids. Fields on a grid are flat arrays of size nx*ny*nz, x fastest:
/// index = i + nx * (j + ny * k). Coordinates in mm.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fgs::core {

/// A regular grid of cubic cells (voxels) of edge h [mm]; origin is the corner of cell (0,0,0) [mm].
struct Grid3 {
  int nx = 0, ny = 0, nz = 0;
  double h = 0.1;
  std::array<double, 3> origin{0.0, 0.0, 0.0};

  /// Number of cells nx*ny*nz.
  std::size_t size() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
  /// Flat index of cell (i,j,k), x fastest.
  std::size_t index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * std::size_t(k));
  }
  /// Centre of cell (i,j,k) [mm].
  std::array<double, 3> center(int i, int j, int k) const {
    return {origin[0] + (i + 0.5) * h, origin[1] + (j + 0.5) * h, origin[2] + (k + 0.5) * h};
  }
  /// Cell volume [mm^3].
  double cell_volume() const { return h * h * h; }
  /// The grid coarsened by an integer factor (each coarse cell holds factor^3 fine cells).
  /// Requires nx, ny, nz divisible by factor.
  Grid3 coarsened(int factor) const {
    return Grid3{nx / factor, ny / factor, nz / factor, h * factor, origin};
  }
};

/// uint8 voxel labels shared by the geometry, defect and regeneration models.
enum class Label : std::uint8_t {
  kVoid = 0,        ///< outside every region (not simulated)
  kPore = 1,        ///< tissue space inside the scaffold envelope (callus in the pores)
  kScaffold = 2,    ///< Ti-6Al-4V strut
  kCallus = 3,      ///< tissue space around the scaffold (outside the envelope)
  kCortical = 4,    ///< host cortical bone
  kMarrow = 5,      ///< marrow in the medullary canal
  kPlate = 6,       ///< 316L fixation plate
  kScrew = 7,       ///< 316L screw
};

}  // namespace fgs::core
