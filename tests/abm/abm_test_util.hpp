#pragma once
// Small synthetic lattices for the regeneration-model tests.
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/grid.hpp"

namespace fgs::abm::testing {

inline std::uint8_t L(core::Label l) { return std::uint8_t(l); }

/// A box of n sites per axis, all one label.
inline std::vector<std::uint8_t> uniform_box(const core::Grid3& g, core::Label label) {
  return std::vector<std::uint8_t>(g.size(), L(label));
}

/// A synthetic defect along z: two cortical tubes (outer radius r_out, inner r_in, in sites) with
/// marrow inside, occupying z < bone_len and z >= nz - bone_len; in the gap a scaffold cylinder of
/// radius r_out made of square struts (period `period`, strut `strut` sites) with pores between; a
/// callus ring r_out <= r < r_callus along the whole length; void outside.
inline std::vector<std::uint8_t> defect_lattice(const core::Grid3& g, int bone_len, double r_in,
                                                double r_out, double r_callus, int period, int strut) {
  using core::Label;
  std::vector<std::uint8_t> lab(g.size(), L(Label::kVoid));
  const double cx = g.nx / 2.0, cy = g.ny / 2.0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double r = std::hypot(i + 0.5 - cx, j + 0.5 - cy);
        const bool bone_layer = k < bone_len || k >= g.nz - bone_len;
        Label l = Label::kVoid;
        if (r < r_callus && r >= r_out) {
          l = Label::kCallus;
        } else if (r < r_out) {
          if (bone_layer) {
            l = r >= r_in ? Label::kCortical : Label::kMarrow;
          } else {
            const int a = i % period < strut, b = j % period < strut, c = (k - bone_len) % period < strut;
            l = (a + b + c >= 2) ? Label::kScaffold : Label::kPore;
          }
        }
        lab[g.index(i, j, k)] = L(l);
      }
  return lab;
}

}  // namespace fgs::abm::testing
