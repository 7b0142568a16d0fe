#pragma once
// Shared helpers of the defect tests: a coarse version of the default case and synthetic scaffolds.
#include <cmath>
#include <span>

#include "core/grid.hpp"
#include "defect/defect_model.hpp"

namespace fgs::defect::test {

/// The default case on a coarse lattice (0.5 mm sites) so that tests run in milliseconds.
inline DefectSpec coarse_spec(double lattice_mm = 0.5) {
  DefectSpec s;
  s.materials.granulation = {0.2, 0.167, 1e-2, 0.8, 2300, 2300};
  s.materials.fibrous = {2, 0.167, 1e-2, 0.8, 2300, 2300};
  s.materials.cartilage = {10, 0.3, 0.5e-2, 0.8, 3700, 2300};
  s.materials.immature_bone = {1000, 0.3, 10e-2, 0.8, 13940, 2300};
  s.materials.mature_bone = {17000, 0.3, 37e-2, 0.8, 13940, 2300};
  s.materials.cortical_bone = {17000, 0.3, 1e-5, 0.04, 13920, 2300};
  s.materials.marrow = {2, 0.167, 1e-2, 0.8, 2300, 2300};
  s.materials.titanium = {104000, 0.3, 0, 0, 0, 0};
  s.materials.steel = {200000, 0.305, 0, 0, 0, 0};
  s.mesh.lattice_mm = lattice_mm;
  s.mesh.grid_multiple = 4;
  s.mesh.fe_factor = 2;
  return s;
}

/// A synthetic scaffold in the scaffold frame: solid disks 1 mm thick every 3 mm along z plus a solid
/// ring at the rim (r > R - 1 mm), pores elsewhere inside the envelope (r <= R, 0 <= z <= H).
inline ScaffoldVoxelizer disk_scaffold(double radius_mm, double height_mm) {
  return [=](const core::Grid3& g, std::span<std::uint8_t> labels) {
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const auto c = g.center(i, j, k);
          const double r = std::hypot(c[0], c[1]);
          if (r > radius_mm || c[2] < 0 || c[2] > height_mm) continue;
          const bool solid = std::fmod(c[2], 3.0) < 1.0 || r > radius_mm - 1.0;
          labels[g.index(i, j, k)] = std::uint8_t(solid ? core::Label::kScaffold : core::Label::kPore);
        }
  };
}

}  // namespace fgs::defect::test
