#pragma once
/// The plated-defect model on the regeneration lattice: one core::Label per site for the whole model
/// (bone segments, marrow, callus, scaffold and its pores, plate, screws, void).
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/grid.hpp"
#include "defect/defect_spec.hpp"

namespace fgs::defect {

/// Writes core::Label::kScaffold or core::Label::kPore into the cells of `grid` that lie inside the
/// scaffold envelope and leaves the others untouched. `grid` is in the scaffold frame (axis z, centred
/// on x = y = 0, z from 0 to the scaffold height); labels has grid.size() entries (x fastest) and is
/// kVoid on entry. Example: [&](const core::Grid3& g, std::span<std::uint8_t> l) {
/// geometry::voxelize(solved, g, l); }.
using ScaffoldVoxelizer = std::function<void(const core::Grid3&, std::span<std::uint8_t>)>;

/// Lattice indices [lo, hi) along each axis.
struct SiteBox {
  std::array<int, 3> lo{0, 0, 0}, hi{0, 0, 0};
};

/// The labelled model. Site layers along z: bone from k = 0 (distal end face, z = 0) to
/// k = proximal_end_k (proximal end face at z = proximal_end_k * h); the defect is the layers
/// [defect_k0, defect_k1). Layers above proximal_end_k (padding to grid_multiple) are void.
struct DefectModel {
  DefectSpec spec;                  ///< the case it was built from
  core::Grid3 lattice;              ///< site grid [mm]; x = y = 0 is the bone axis (a site boundary)
  std::vector<std::uint8_t> labels;  ///< lattice.size() core::Label values, x fastest
  int distal_end_k = 0;             ///< first bone layer; the distal end face is its bottom, z = 0
  int proximal_end_k = 0;           ///< one past the last bone layer; the proximal end face plane
  int defect_k0 = 0, defect_k1 = 0;  ///< defect layers [k0, k1)
  SiteBox scaffold_box;             ///< sites handed to the voxelizer (the scaffold's bounding box)
  std::array<double, 3> scaffold_origin_mm{0, 0, 0};  ///< model position of the scaffold frame origin
  /// z of the distal / proximal bone end faces [mm].
  double distal_face_z_mm() const { return lattice.origin[2] + distal_end_k * lattice.h; }
  double proximal_face_z_mm() const { return lattice.origin[2] + proximal_end_k * lattice.h; }
  /// Number of sites with each label value (8 entries).
  std::array<std::size_t, 8> label_counts() const;
};

/// Build the labelled lattice of `spec` (validated first: throws core::InputError on a bad spec) with
/// the scaffold written by `voxelize`. Label priority, later wins: callus (defect region within the
/// callus radius, and the sleeve over the bone ends), cortical bone and marrow (segments), scaffold
/// and pores (only kScaffold / kPore from the voxelizer are taken), plate, screws. Lengths are rounded
/// to whole sites; x and y extents padded by mesh.margin_mm and rounded out to multiples of
/// mesh.grid_multiple sites, so every FE factor dividing grid_multiple tiles the lattice exactly and the
/// bone axis lies on an element boundary.
DefectModel build_defect(const DefectSpec& spec, const ScaffoldVoxelizer& voxelize);

}  // namespace fgs::defect
