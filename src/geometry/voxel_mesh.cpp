#include "geometry/voxel_mesh.hpp"

#include <algorithm>
#include <stdexcept>

namespace fgs::geometry {

namespace {

/// Face-connected components of the voxels in `set` (bits of a 2x2x2 block); returns their masks.
std::vector<unsigned> components(unsigned set) {
  std::vector<unsigned> comps;
  unsigned left = set & 0xFFu;
  while (left) {
    unsigned comp = left & (~left + 1u);  // lowest bit
    for (bool grew = true; grew;) {
      grew = false;
      for (int b = 0; b < 8; ++b) {
        if (!(comp >> b & 1u)) continue;
        for (int axis = 0; axis < 3; ++axis) {
          const int nb = b ^ (1 << axis);
          if ((left >> nb & 1u) && !(comp >> nb & 1u)) {
            comp |= 1u << nb;
            grew = true;
          }
        }
      }
    }
    comps.push_back(comp);
    left &= ~comp;
  }
  return comps;
}

/// For each 2x2x2 configuration, the empty voxels to fill to make it well-composed (0 if it is).
struct FillTable {
  std::array<std::uint8_t, 256> fill{};
  FillTable() {
    for (unsigned m = 0; m < 256; ++m) {
      unsigned cur = m;
      while (!block_well_composed(cur)) {
        const auto solid = components(cur);
        if (solid.size() > 1) {
          // Fill the empty voxel touching the most solid groups (lowest bit on ties).
          int best = -1, best_n = -1;
          for (int b = 0; b < 8; ++b) {
            if (cur >> b & 1u) continue;
            int n = 0;
            for (unsigned c : solid) {
              bool touch = false;
              for (int axis = 0; axis < 3; ++axis) touch |= (c >> (b ^ (1 << axis)) & 1u) != 0;
              n += touch;
            }
            if (n > best_n) { best_n = n; best = b; }
          }
          cur |= 1u << best;
          continue;
        }
        // Empty space split: fill every empty group but the largest (lowest bit on ties).
        auto empty = components(~cur & 0xFFu);
        std::size_t keep = 0;
        for (std::size_t i = 1; i < empty.size(); ++i)
          if (__builtin_popcount(empty[i]) > __builtin_popcount(empty[keep])) keep = i;
        for (std::size_t i = 0; i < empty.size(); ++i)
          if (i != keep) cur |= empty[i];
      }
      fill[m] = std::uint8_t(cur & ~m);
    }
  }
};

const FillTable& fill_table() {
  static const FillTable table;
  return table;
}

}  // namespace

bool block_well_composed(unsigned mask) {
  mask &= 0xFFu;
  return components(mask).size() <= 1 && components(~mask & 0xFFu).size() <= 1;
}

VoxelMesh mesh_voxels(const core::Grid3& grid, std::span<const std::uint8_t> labels,
                      std::uint8_t solid_label) {
  if (labels.size() != grid.size()) throw std::invalid_argument("mesh_voxels: labels.size() != grid.size()");
  // Padded occupancy (one empty layer on every side): cell (i, j, k) at (i+1, j+1, k+1).
  const int px = grid.nx + 2, py = grid.ny + 2, pz = grid.nz + 2;
  auto at = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(px) * (std::size_t(j) + std::size_t(py) * k); };
  std::vector<std::uint8_t> occ(std::size_t(px) * py * pz, 0);
  for (int k = 0; k < grid.nz; ++k)
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i)
        occ[at(i + 1, j + 1, k + 1)] = labels[grid.index(i, j, k)] == solid_label;

  VoxelMesh mesh;
  mesh.grid = grid;
  // 1. Make well-composed: sweep the 2x2x2 blocks (block (i,j,k) has low corner cell (i,j,k) of the
  //    padded grid) until a sweep changes nothing. Only fills, so it terminates.
  const auto& table = fill_table();
  for (bool changed = true; changed;) {
    changed = false;
    for (int k = 0; k + 1 < pz; ++k)
      for (int j = 0; j + 1 < py; ++j)
        for (int i = 0; i + 1 < px; ++i) {
          unsigned m = 0;
          for (int b = 0; b < 8; ++b) m |= unsigned(occ[at(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2))]) << b;
          if (m == 0 || m == 0xFF) continue;
          const unsigned f = table.fill[m];
          if (!f) continue;
          for (int b = 0; b < 8; ++b)
            if (f >> b & 1u) {
              occ[at(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2))] = 1;
              ++mesh.filled_voxels;
            }
          changed = true;
        }
  }
  for (std::uint8_t v : occ) mesh.solid_voxels += v;
  // The padding may have been filled: mesh the whole padded grid, shifting corners back by one.
  mesh.grid.nx = px;
  mesh.grid.ny = py;
  mesh.grid.nz = pz;
  mesh.grid.origin = {grid.origin[0] - grid.h, grid.origin[1] - grid.h, grid.origin[2] - grid.h};

  // 2. Boundary faces, two triangles each, per z slice in order (deterministic).
  std::vector<std::vector<std::array<std::int32_t, 9>>> slices(pz);
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < pz; ++k) {
    auto& out = slices[k];
    auto quad = [&](const std::array<std::int32_t, 3>& a, const std::array<std::int32_t, 3>& b,
                    const std::array<std::int32_t, 3>& c, const std::array<std::int32_t, 3>& d) {
      out.push_back({a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]});
      out.push_back({a[0], a[1], a[2], c[0], c[1], c[2], d[0], d[1], d[2]});
    };
    for (int j = 0; j < py; ++j)
      for (int i = 0; i < px; ++i) {
        if (!occ[at(i, j, k)]) continue;
        const int i1 = i + 1, j1 = j + 1, k1 = k + 1;
        if (i + 1 >= px || !occ[at(i + 1, j, k)]) quad({i1, j, k}, {i1, j1, k}, {i1, j1, k1}, {i1, j, k1});
        if (i == 0 || !occ[at(i - 1, j, k)]) quad({i, j, k}, {i, j, k1}, {i, j1, k1}, {i, j1, k});
        if (j + 1 >= py || !occ[at(i, j + 1, k)]) quad({i, j1, k}, {i, j1, k1}, {i1, j1, k1}, {i1, j1, k});
        if (j == 0 || !occ[at(i, j - 1, k)]) quad({i, j, k}, {i1, j, k}, {i1, j, k1}, {i, j, k1});
        if (k + 1 >= pz || !occ[at(i, j, k + 1)]) quad({i, j, k1}, {i1, j, k1}, {i1, j1, k1}, {i, j1, k1});
        if (k == 0 || !occ[at(i, j, k - 1)]) quad({i, j, k}, {i, j1, k}, {i1, j1, k}, {i1, j, k});
      }
  }
  std::size_t total = 0;
  for (const auto& s : slices) total += s.size();
  mesh.triangles.reserve(total);
  for (auto& s : slices) {
    mesh.triangles.insert(mesh.triangles.end(), s.begin(), s.end());
    std::vector<std::array<std::int32_t, 9>>().swap(s);
  }
  return mesh;
}

}  // namespace fgs::geometry
