#pragma once
/// Mid-plane sections of per-element fields for the stress and tissue maps (row 0 = top = largest z).
#include <cstdint>
#include <vector>

#include "core/grid.hpp"

namespace fgs::cli {

/// A rectangular window of a grid: cells [i0, i1) x [k0, k1) of the x–z plane at row j, or
/// [j0, j1) x [k0, k1) of the y–z plane at column i.
struct Section {
  int w = 0, h = 0;
  std::vector<float> values;
  std::vector<std::uint8_t> mask;  ///< 1 where the cell belongs to the shown region
  double cell_mm = 0;              ///< cell edge [mm] (the grid's h), for the map's scale bar
};

/// The x–z plane (y index `j`) or y–z plane (x index `i`, when `yz`), cells [a0, a1) across and
/// [k0, k1) along z. mask_field > 0 marks the shown region.
Section mid_section(const core::Grid3& g, const std::vector<float>& field,
                    const std::vector<float>& mask_field, bool yz, int plane, int a0, int a1, int k0,
                    int k1);

/// Index of the cell whose centre is nearest to coordinate c [mm] along axis (0 x, 1 y, 2 z).
int cell_at(const core::Grid3& g, int axis, double c);

}  // namespace fgs::cli
