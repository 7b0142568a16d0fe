#pragma once
/// VTK XML ImageData (.vti) output of cell fields on a core::Grid3, for ParaView.
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "core/grid.hpp"

namespace fgs::io {

/// One cell field: `components` values per cell, cell-major (all components of cell 0, then cell 1),
/// cells in grid order (x fastest); data->size() == grid.size() * components. Not owning.
struct VtiField {
  std::string name;
  std::variant<const std::vector<std::uint8_t>*, const std::vector<float>*> data;
  int components = 1;
};

/// The bytes of a .vti file: ImageData with the grid's extent, origin and spacing [mm], the fields as
/// CellData, binary raw appended encoding with UInt64 headers, little-endian. Throws
/// std::invalid_argument if a field's size does not match the grid or a name is empty or repeated.
std::string encode_vti(const core::Grid3& grid, const std::vector<VtiField>& cell_fields);

}  // namespace fgs::io
