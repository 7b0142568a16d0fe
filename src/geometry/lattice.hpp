#pragma once
/// The solved design as an implicit field, and its voxelisation on any grid.
///
/// Placement rule: the scaffold frame is the grid's world frame. The cylinder axis is the world z axis
/// at x = y = 0 (plus `offset_mm`), the envelope spans z in [0, height] (plus offset). A grid cell belongs
/// to the envelope when its centre does (inner_radius <= r <= outer radius, 0 <= z <= height).
/// Lattice placement inside the envelope: strut axes (cubic) / phase origin (TPMS) on the cylinder axis
/// and at mid-height; for graded cell size the phase is integrated from there.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/grid.hpp"
#include "geometry/design.hpp"

namespace fgs::geometry {

/// A design whose closure variable holds its solved value, with the tables its field needs.
/// Build it with prepare(); it is read-only afterwards and safe to share between threads.
struct SolvedDesign {
  Design design;
  double tpms_pore_fraction = 0.0;   ///< pore / cell at the level (kCell grading, TPMS)
  double tpms_strut_fraction = 0.0;  ///< strut / cell at the level (kCell grading, TPMS)
  /// kCell grading, axial / uniform: u_z at z = i * height / (n - 1), relative to mid-height [cells].
  std::vector<double> phase_z;
  /// kCell grading, radial: rho(r) = integral_0^r dr / a(r) at r = i * R / (n - 1) [cells].
  std::vector<double> phase_r;
  /// Radial profile factor (radial value without scale) at r = r_i + i (R - r_i) / (n - 1).
  std::vector<double> radial_table;
};

/// Precompute the field of a valid design (geometry::validate(design).ok()); throws
/// std::invalid_argument with the validation message otherwise.
SolvedDesign prepare(const Design& design);

/// Pore size p(r, z) [mm] of a design at radius r and height z [mm] (for plots and reports).
double pore_size(const Design& design, double r_mm, double z_mm);

/// Extremes of the local lattice over the envelope (sampled on an n x n grid in r and z, ends included).
struct LatticeExtremes {
  double min_pore_mm = 0, max_pore_mm = 0;
  double min_strut_mm = 0, max_strut_mm = 0;
  double min_cell_mm = 0, max_cell_mm = 0;
  double cell_count = 0;  ///< integral of dV / a^3 over the envelope: number of unit cells
};
LatticeExtremes extremes(const SolvedDesign& solved, int n = 201);

/// True if the point (x, y, z) [mm, scaffold frame] is solid (inside a strut); points outside the
/// envelope are evaluated as if the lattice extended there.
bool solid_at(const SolvedDesign& solved, double x, double y, double z);

/// The lattice's axial coordinate u_z [cells] at radius r and height z [mm, scaffold frame]: one unit
/// per unit cell along the axis, 0 at mid-height; the horizontal struts (cubic lattices) lie at integer
/// values, so floor(u_z) numbers the rows of pores. It depends on r only for cell-size grading of a
/// radial profile (cells there are not planar layers).
double axial_phase(const SolvedDesign& solved, double r_mm, double z_mm);

/// The smallest grid at edge h [mm] that holds the envelope: nx = ny = ceil(D / h), nz = ceil(H / h),
/// centred on the axis in x and y, origin z = 0.
core::Grid3 scaffold_grid(const SolvedDesign& solved, double h_mm);

/// Label every cell of `grid` whose centre lies inside the envelope as core::Label::kScaffold (solid)
/// or core::Label::kPore; cells outside are left untouched. `labels` has grid.size() entries (x
/// fastest). `offset_mm` is the world position of the scaffold frame origin (centre of the bottom
/// face). Parallel over z slices; the result does not depend on the thread count.
void voxelize(const SolvedDesign& solved, const core::Grid3& grid, std::span<std::uint8_t> labels,
              std::array<double, 3> offset_mm = {0.0, 0.0, 0.0});

/// Voxel counts of a labelled grid.
struct VoxelCounts {
  std::size_t scaffold = 0, pore = 0;
  /// pore / (pore + scaffold): the voxelised porosity of the envelope.
  double porosity() const { return scaffold + pore ? double(pore) / double(scaffold + pore) : 0.0; }
};
VoxelCounts count_labels(std::span<const std::uint8_t> labels);

}  // namespace fgs::geometry
