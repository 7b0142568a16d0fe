#include "defect/defect_spec.hpp"

#include <cmath>

#include "core/violation.hpp"
#include "core/fingerprint.hpp"
#include "core/format.hpp"

namespace fgs::defect {

namespace {
constexpr int kMaxScrews = 20;  // per segment

void fail(core::FirstViolation& r, const std::string& key, double value, const std::string& rule) {
  r.require(false, key, value, rule);
}
void positive(core::FirstViolation& r, const std::string& key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) fail(r, key, v, "must be > 0");
}
void non_negative(core::FirstViolation& r, const std::string& key, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) fail(r, key, v, "must be >= 0");
}
void check_material(core::FirstViolation& r, const std::string& key, const SiteMaterial& m) {
  positive(r, key + ".youngs_MPa", m.youngs_MPa);
  if (!(m.poisson >= 0.0 && m.poisson < 0.5)) fail(r, key + ".poisson", m.poisson, "must be in [0, 0.5)");
  non_negative(r, key + ".permeability_mm4_per_Ns", m.permeability_mm4_per_Ns);
  if (!(m.porosity >= 0.0 && m.porosity < 1.0)) fail(r, key + ".porosity", m.porosity, "must be in [0, 1)");
  if (m.porosity > 0.0) {
    positive(r, key + ".grain_bulk_MPa", m.grain_bulk_MPa);
    positive(r, key + ".fluid_bulk_MPa", m.fluid_bulk_MPa);
  }
}
}  // namespace

core::Violation DefectSpec::validate() const {
  core::FirstViolation r;
  positive(r, "bone.outer_diameter_mm", bone_outer_diameter_mm);
  positive(r, "bone.inner_diameter_mm", bone_inner_diameter_mm);
  if (bone_inner_diameter_mm >= bone_outer_diameter_mm)
    fail(r, "bone.inner_diameter_mm", bone_inner_diameter_mm, "must be < bone.outer_diameter_mm");
  positive(r, "bone.distal_segment_mm", distal_segment_mm);
  positive(r, "bone.proximal_segment_mm", proximal_segment_mm);
  positive(r, "defect.length_mm", defect_length_mm);
  positive(r, "scaffold.diameter_mm", scaffold_diameter_mm);
  positive(r, "scaffold.height_mm", scaffold_height_mm);
  non_negative(r, "scaffold.offset_mm", scaffold_offset_mm);
  if (scaffold_offset_mm + scaffold_height_mm > defect_length_mm + 1e-9)
    fail(r, "scaffold.height_mm", scaffold_height_mm, "scaffold.offset_mm + height_mm must be <= defect.length_mm");
  non_negative(r, "callus.thickness_mm", callus_thickness_mm);
  non_negative(r, "callus.overlap_mm", callus_overlap_mm);
  if (callus_overlap_mm > std::min(distal_segment_mm, proximal_segment_mm))
    fail(r, "callus.overlap_mm", callus_overlap_mm, "must not exceed a bone segment's length");
  positive(r, "plate.width_mm", plate.width_mm);
  positive(r, "plate.thickness_mm", plate.thickness_mm);
  positive(r, "plate.length_mm", plate.length_mm);
  non_negative(r, "plate.gap_mm", plate.gap_mm);
  if (plate.length_mm > total_length_mm())
    fail(r, "plate.length_mm", plate.length_mm, "must not exceed the bone length (segments + defect)");
  if (plate.width_mm > bone_outer_diameter_mm)
    fail(r, "plate.width_mm", plate.width_mm, "must be <= bone.outer_diameter_mm");
  if (screws.count_per_segment < 0 || screws.count_per_segment > kMaxScrews)
    fail(r, "screws.count_per_segment", screws.count_per_segment, core::in_range_rule(0, kMaxScrews));
  if (screws.count_per_segment > 0) {
    positive(r, "screws.diameter_mm", screws.diameter_mm);
    if (screws.diameter_mm >= plate.width_mm)
      fail(r, "screws.diameter_mm", screws.diameter_mm, "must be < plate.width_mm");
  }
  if (int(screws.positions_mm.size()) != screws.count_per_segment)
    fail(r, "screws.positions_mm", double(screws.positions_mm.size()),
         "must have screws.count_per_segment entries");
  const double screw_r = 0.5 * screws.diameter_mm;
  const double plate_reach = 0.5 * (plate.length_mm - defect_length_mm);  // plate length over each segment
  for (std::size_t i = 0; i < screws.positions_mm.size(); ++i) {
    const double p = screws.positions_mm[i];
    const std::string key = "screws.positions_mm[" + std::to_string(i) + "]";
    if (!(p - screw_r >= 0.0)) fail(r, key, p, "the screw must lie in the bone segment (position >= diameter/2)");
    if (p + screw_r > std::min(distal_segment_mm, proximal_segment_mm))
      fail(r, key, p, "the screw must lie in both bone segments (position + diameter/2 <= segment length)");
    if (p + screw_r > plate_reach + 1e-9)
      fail(r, key, p, "the screw must pass through the plate (position + diameter/2 <= (plate length - defect)/2)");
    if (i > 0 && p - screws.positions_mm[i - 1] < screws.diameter_mm)
      fail(r, key, p, "positions must increase by at least one screw diameter");
  }
  check_material(r, "materials.granulation", materials.granulation);
  check_material(r, "materials.fibrous", materials.fibrous);
  check_material(r, "materials.cartilage", materials.cartilage);
  check_material(r, "materials.immature_bone", materials.immature_bone);
  check_material(r, "materials.mature_bone", materials.mature_bone);
  check_material(r, "materials.cortical_bone", materials.cortical_bone);
  check_material(r, "materials.marrow", materials.marrow);
  check_material(r, "materials.titanium", materials.titanium);
  check_material(r, "materials.steel", materials.steel);
  non_negative(r, "load.axial_N", load.axial_N);
  non_negative(r, "load.moment_Nmm", load.moment_Nmm);
  for (int i = 0; i < 2; ++i)
    if (!(std::abs(load.moment_axis[std::size_t(i)]) <= 1e6))
      fail(r, "load.moment_axis[" + std::to_string(i) + "]", load.moment_axis[std::size_t(i)],
           core::in_range_rule(-1e6, 1e6));
  if (load.moment_axis[2] != 0.0)
    fail(r, "load.moment_axis[2]", load.moment_axis[2], "a bending moment has no z component");
  if (load.moment_Nmm > 0.0 && std::hypot(load.moment_axis[0], load.moment_axis[1]) == 0.0)
    fail(r, "load.moment_axis", 0.0, "must be a non-zero direction");
  // Ranges of the mesh keep a model within what a workstation can hold and an FE element within a
  // few lattice sites per axis; the memory estimate refuses what is in range but too large.
  if (!(mesh.lattice_mm > 0.0 && mesh.lattice_mm <= 10.0))
    fail(r, "mesh.lattice_mm", mesh.lattice_mm, core::in_range_rule(0, 10, true));
  if (mesh.grid_multiple < 1 || mesh.grid_multiple > 1024)
    fail(r, "mesh.grid_multiple", mesh.grid_multiple, core::in_range_rule(1, 1024));
  if (mesh.fe_factor < 1 || mesh.fe_factor > 64)
    fail(r, "mesh.fe_factor", mesh.fe_factor, core::in_range_rule(1, 64));
  if (mesh.fe_factor >= 1 && mesh.grid_multiple >= 1 && mesh.grid_multiple % mesh.fe_factor != 0)
    fail(r, "mesh.fe_factor", mesh.fe_factor, "must divide mesh.grid_multiple");
  if (!(mesh.margin_mm >= 0.0 && mesh.margin_mm <= 100.0))
    fail(r, "mesh.margin_mm", mesh.margin_mm, core::in_range_rule(0, 100));
  const double lengths[] = {distal_segment_mm, proximal_segment_mm, defect_length_mm, scaffold_height_mm};
  for (double len : lengths)
    if (len / mesh.lattice_mm < 2.0)
      fail(r, "mesh.lattice_mm", mesh.lattice_mm, "every length must span at least 2 lattice sites");
  r.add(cells.validate(), "cells");
  return r.result();
}

ElementFactor element_factor(const DefectSpec& spec, double element_mm) {
  const double ratio = element_mm / spec.mesh.lattice_mm;
  const int k = std::isfinite(ratio) && ratio < 1e6 ? int(std::lround(ratio)) : 0;
  if (!(element_mm > 0) || k < 1 || std::abs(ratio - k) > 1e-6 || spec.mesh.grid_multiple % k != 0)
    return {0, "an integer multiple k of mesh.lattice_mm (" + core::format_number(spec.mesh.lattice_mm) +
                   ") with k dividing mesh.grid_multiple (" + std::to_string(spec.mesh.grid_multiple) +
                   ")"};
  return {k, ""};
}

std::string fingerprint(const DefectSpec& s) {
  core::Fingerprint f;
  f.add("bone.outer_diameter_mm", s.bone_outer_diameter_mm)
      .add("bone.inner_diameter_mm", s.bone_inner_diameter_mm)
      .add("bone.distal_segment_mm", s.distal_segment_mm)
      .add("bone.proximal_segment_mm", s.proximal_segment_mm)
      .add("bone.marrow", s.marrow)
      .add("defect.length_mm", s.defect_length_mm)
      .add("scaffold.diameter_mm", s.scaffold_diameter_mm)
      .add("scaffold.height_mm", s.scaffold_height_mm)
      .add("scaffold.offset_mm", s.scaffold_offset_mm)
      .add("callus.thickness_mm", s.callus_thickness_mm)
      .add("callus.overlap_mm", s.callus_overlap_mm);
  f.add("cells.seed_marrow", s.cells.seed_marrow)
      .add("cells.marrow_seed_depth_mm", s.cells.marrow_seed_depth_mm)
      .add("cells.seed_periosteum", s.cells.seed_periosteum)
      .add("cells.periosteum_seed_length_mm", s.cells.periosteum_seed_length_mm)
      .add("cells.seed_layer_spacing", s.cells.seed_layer_spacing)
      .add("cells.seed_cortical_end_faces", s.cells.seed_cortical_end_faces)
      .add("cells.marrow_cells_migrate_only", s.cells.marrow_cells_migrate_only);
  f.add("plate.width_mm", s.plate.width_mm)
      .add("plate.thickness_mm", s.plate.thickness_mm)
      .add("plate.length_mm", s.plate.length_mm)
      .add("plate.gap_mm", s.plate.gap_mm);
  f.add("screws.count_per_segment", s.screws.count_per_segment)
      .add("screws.diameter_mm", s.screws.diameter_mm)
      .add("screws.positions_mm", s.screws.positions_mm);
  const std::pair<const char*, const SiteMaterial*> materials[] = {
      {"granulation", &s.materials.granulation},     {"fibrous", &s.materials.fibrous},
      {"cartilage", &s.materials.cartilage},         {"immature_bone", &s.materials.immature_bone},
      {"mature_bone", &s.materials.mature_bone},     {"cortical_bone", &s.materials.cortical_bone},
      {"marrow", &s.materials.marrow},               {"titanium", &s.materials.titanium},
      {"steel", &s.materials.steel}};
  for (const auto& [name, m] : materials) {
    const std::string k = std::string("materials.") + name;
    f.add(k + ".youngs_MPa", m->youngs_MPa)
        .add(k + ".poisson", m->poisson)
        .add(k + ".permeability_mm4_per_Ns", m->permeability_mm4_per_Ns)
        .add(k + ".porosity", m->porosity)
        .add(k + ".grain_bulk_MPa", m->grain_bulk_MPa)
        .add(k + ".fluid_bulk_MPa", m->fluid_bulk_MPa);
  }
  f.add("load.axial_N", s.load.axial_N)
      .add("load.moment_Nmm", s.load.moment_Nmm)
      .add("load.moment_axis", std::vector<double>(s.load.moment_axis.begin(), s.load.moment_axis.end()));
  f.add("mesh.lattice_mm", s.mesh.lattice_mm)
      .add("mesh.fe_factor", s.mesh.fe_factor)
      .add("mesh.margin_mm", s.mesh.margin_mm)
      .add("mesh.grid_multiple", s.mesh.grid_multiple);
  return f.text();
}

}  // namespace fgs::defect
