#include "cli/section_maps.hpp"

#include <algorithm>
#include <cmath>

namespace fgs::cli {

Section mid_section(const core::Grid3& g, const std::vector<float>& field,
                    const std::vector<float>& mask_field, bool yz, int plane, int a0, int a1, int k0,
                    int k1) {
  Section s;
  s.w = a1 - a0;
  s.h = k1 - k0;
  s.cell_mm = g.h;
  s.values.resize(std::size_t(s.w) * s.h);
  s.mask.resize(s.values.size());
  for (int row = 0; row < s.h; ++row)
    for (int c = 0; c < s.w; ++c) {
      const int k = k1 - 1 - row, a = a0 + c;
      const std::size_t e = yz ? g.index(plane, a, k) : g.index(a, plane, k);
      s.values[std::size_t(row) * s.w + c] = field[e];
      s.mask[std::size_t(row) * s.w + c] = mask_field[e] > 0.0f;
    }
  return s;
}

int cell_at(const core::Grid3& g, int axis, double c) {
  const int n = axis == 0 ? g.nx : axis == 1 ? g.ny : g.nz;
  const int i = int(std::floor((c - g.origin[axis]) / g.h));
  return std::clamp(i, 0, n - 1);
}

}  // namespace fgs::cli
