#include "defect/defect_model.hpp"

#include <cmath>
#include <stdexcept>

namespace fgs::defect {

namespace {
using core::Label;
constexpr std::uint8_t u8(Label l) { return static_cast<std::uint8_t>(l); }

int sites(double length_mm, double h) { return int(std::lround(length_mm / h)); }

/// Smallest multiple of m (in sites) at or beyond x / h, away from zero.
int round_out(double x_mm, double h, int m, bool up) {
  const double s = x_mm / h / m;
  return m * int(up ? std::ceil(s - 1e-9) : std::floor(s + 1e-9));
}
}  // namespace

std::array<std::size_t, 8> DefectModel::label_counts() const {
  std::array<std::size_t, 8> c{};
  for (std::uint8_t l : labels)
    if (l < 8) ++c[l];
  return c;
}

DefectModel build_defect(const DefectSpec& spec, const ScaffoldVoxelizer& voxelize) {
  core::throw_if_broken(spec.validate(), "defect");
  DefectModel m;
  m.spec = spec;
  const double h = spec.mesh.lattice_mm;
  const int mult = spec.mesh.grid_multiple;
  const double ro = 0.5 * spec.bone_outer_diameter_mm, ri = 0.5 * spec.bone_inner_diameter_mm;
  const double rs = 0.5 * spec.scaffold_diameter_mm;
  const double rc = rs + spec.callus_thickness_mm;
  const double plate_in = ro + spec.plate.gap_mm, plate_out = plate_in + spec.plate.thickness_mm;
  const double half_w = 0.5 * spec.plate.width_mm;

  // Axial layout in sites.
  m.distal_end_k = 0;
  m.defect_k0 = sites(spec.distal_segment_mm, h);
  m.defect_k1 = m.defect_k0 + sites(spec.defect_length_mm, h);
  m.proximal_end_k = m.defect_k1 + sites(spec.proximal_segment_mm, h);

  // Lattice extents.
  const double reach = std::max(ro, rc);
  const double margin = spec.mesh.margin_mm;
  const int i_lo = round_out(-(std::max(plate_out, reach) + margin), h, mult, false);
  const int i_hi = round_out(reach + margin, h, mult, true);
  const int j_hi = round_out(std::max(reach, half_w) + margin, h, mult, true);
  const int j_lo = -j_hi;
  m.lattice.h = h;
  m.lattice.nx = i_hi - i_lo;
  m.lattice.ny = j_hi - j_lo;
  m.lattice.nz = round_out(m.proximal_end_k * h, h, mult, true);
  m.lattice.origin = {i_lo * h, j_lo * h, 0.0};
  const core::Grid3& g = m.lattice;
  m.labels.assign(g.size(), u8(Label::kVoid));

  // z of layer centres and region tests.
  const double z_d0 = m.defect_k0 * h, z_d1 = m.defect_k1 * h;
  const double z_mid = 0.5 * (z_d0 + z_d1);
  const double overlap = spec.callus_overlap_mm;
  const double plate_z0 = z_mid - 0.5 * spec.plate.length_mm, plate_z1 = z_mid + 0.5 * spec.plate.length_mm;
  std::vector<double> screw_z;
  for (double p : spec.screws.positions_mm) {
    screw_z.push_back(z_d0 - p);
    screw_z.push_back(z_d1 + p);
  }
  const double rscrew = 0.5 * spec.screws.diameter_mm;

  const std::uint8_t canal = spec.marrow ? u8(Label::kMarrow) : u8(Label::kVoid);
  for (int k = 0; k < m.proximal_end_k; ++k) {
    const double z = (k + 0.5) * h;
    const bool in_defect = k >= m.defect_k0 && k < m.defect_k1;
    const bool in_sleeve = z >= z_d0 - overlap && z <= z_d1 + overlap;
    const bool in_plate_z = z >= plate_z0 && z <= plate_z1;
    // Half-width in y of the screw cut by this layer (at most one screw per layer: they are at least a
    // diameter apart), or < 0 if none.
    double screw_y2 = -1.0;
    for (double zs : screw_z) screw_y2 = std::max(screw_y2, rscrew * rscrew - (z - zs) * (z - zs));
    for (int j = 0; j < g.ny; ++j) {
      const double y = g.origin[1] + (j + 0.5) * h;
      const bool plate_row = in_plate_z && std::abs(y) <= half_w;
      const bool screw_row = screw_y2 >= 0.0 && y * y <= screw_y2;
      std::uint8_t* row = &m.labels[g.index(0, j, k)];
      for (int i = 0; i < g.nx; ++i) {
        const double x = g.origin[0] + (i + 0.5) * h;
        const double r2 = x * x + y * y;
        std::uint8_t lab = u8(Label::kVoid);
        if (in_defect) {
          if (r2 < rc * rc) lab = u8(Label::kCallus);
        } else {
          if (r2 < ri * ri) lab = canal;
          else if (r2 < ro * ro) lab = u8(Label::kCortical);
          else if (in_sleeve && r2 < rc * rc) lab = u8(Label::kCallus);
        }
        if (plate_row && x <= -plate_in && x >= -plate_out) lab = u8(Label::kPlate);
        if (screw_row && x >= -plate_out && x <= ro) lab = u8(Label::kScrew);
        row[i] = lab;
      }
    }
  }

  // Scaffold: the voxelizer fills its bounding box in the scaffold frame.
  const int ks0 = m.defect_k0 + sites(spec.scaffold_offset_mm, h);
  const int ks1 = std::min(ks0 + sites(spec.scaffold_height_mm, h), m.defect_k1);
  SiteBox& box = m.scaffold_box;
  box.lo = {std::max(0, int(std::floor((-rs - g.origin[0]) / h))),
            std::max(0, int(std::floor((-rs - g.origin[1]) / h))), ks0};
  box.hi = {std::min(g.nx, int(std::ceil((rs - g.origin[0]) / h))),
            std::min(g.ny, int(std::ceil((rs - g.origin[1]) / h))), ks1};
  m.scaffold_origin_mm = {0.0, 0.0, ks0 * h};
  core::Grid3 sub;
  sub.nx = box.hi[0] - box.lo[0];
  sub.ny = box.hi[1] - box.lo[1];
  sub.nz = box.hi[2] - box.lo[2];
  sub.h = h;
  sub.origin = {g.origin[0] + box.lo[0] * h, g.origin[1] + box.lo[1] * h, 0.0};
  std::vector<std::uint8_t> buf(sub.size(), u8(Label::kVoid));
  if (voxelize) voxelize(sub, std::span<std::uint8_t>(buf));
  for (int k = 0; k < sub.nz; ++k)
    for (int j = 0; j < sub.ny; ++j)
      for (int i = 0; i < sub.nx; ++i) {
        const std::uint8_t v = buf[sub.index(i, j, k)];
        if (v == u8(Label::kVoid)) continue;
        if (v != u8(Label::kScaffold) && v != u8(Label::kPore))
          throw std::invalid_argument("build_defect: the scaffold voxelizer may write only kScaffold or kPore");
        // The scaffold replaces callus (or void at the envelope's rim), never bone, plate or screws.
        std::uint8_t& dst = m.labels[g.index(box.lo[0] + i, box.lo[1] + j, box.lo[2] + k)];
        if (dst == u8(Label::kCallus) || dst == u8(Label::kVoid)) dst = v;
      }
  return m;
}

}  // namespace fgs::defect
