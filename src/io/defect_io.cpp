#include "io/defect_io.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>

#include "core/error.hpp"
#include "core/format.hpp"
#include "io/strict_toml.hpp"

namespace fgs::io {

namespace {
using defect::DefectSpec;
using defect::SiteMaterial;

// 1 m^4/(N s) = 1e12 mm^4/(N s).
constexpr double kM4ToMm4 = 1e12;

// The reader checks types and shapes only; every range and consistency rule is DefectSpec::validate's.

/// A required integer, saturated to int's range (the spec's rule then refuses it, showing the file's text).
int whole(const StrictTable& t, const std::string& key) {
  return static_cast<int>(std::clamp<std::int64_t>(t.integer(key), std::numeric_limits<int>::min(),
                                                   std::numeric_limits<int>::max()));
}

SiteMaterial read_material(const StrictTable& t) {
  SiteMaterial m;
  m.youngs_MPa = t.number("youngs_MPa");
  m.poisson = t.number("poisson");
  // A poroelastic material gives all four fluid keys; a solid (titanium, steel) gives none.
  const bool fluid = t.has("porosity") || t.has("permeability_m4_per_Ns") || t.has("grain_bulk_MPa") ||
                     t.has("fluid_bulk_MPa");
  if (fluid) {
    m.permeability_mm4_per_Ns = t.number("permeability_m4_per_Ns") * kM4ToMm4;
    m.porosity = t.number("porosity");
    m.grain_bulk_MPa = t.number("grain_bulk_MPa");
    m.fluid_bulk_MPa = t.number("fluid_bulk_MPa");
  }
  return m;
}

DefectSpec read(const StrictDocument& doc) {
  doc.require_schema(1);
  const StrictTable root = doc.root();
  DefectSpec s;
  s.name = root.string("name");
  s.description = root.string_or("description", "");

  const StrictTable bone = root.table("bone");
  s.bone_outer_diameter_mm = bone.number("outer_diameter_mm");
  s.bone_inner_diameter_mm = bone.number("inner_diameter_mm");
  s.distal_segment_mm = bone.number("distal_segment_mm");
  s.proximal_segment_mm = bone.number("proximal_segment_mm");
  if (!bone.has("marrow")) bone.fail("marrow", "", "is required (a boolean)");
  s.marrow = bone.boolean_or("marrow", true);

  s.defect_length_mm = root.table("defect").number("length_mm");

  const StrictTable sc = root.table("scaffold");
  s.scaffold_diameter_mm = sc.number("diameter_mm");
  s.scaffold_height_mm = sc.number("height_mm");
  s.scaffold_offset_mm = sc.number("offset_mm");

  const StrictTable callus = root.table("callus");
  s.callus_thickness_mm = callus.number("thickness_mm");
  s.callus_overlap_mm = callus.number("overlap_mm");

  // Optional: the cell sources' defaults are abm::CellSources's.
  if (const auto cells = root.table_opt("cells")) {
    abm::CellSources& c = s.cells;
    c.seed_marrow = cells->boolean_or("seed_marrow", c.seed_marrow);
    c.marrow_seed_depth_mm = cells->number_or("marrow_seed_depth_mm", c.marrow_seed_depth_mm);
    c.seed_periosteum = cells->boolean_or("seed_periosteum", c.seed_periosteum);
    c.periosteum_seed_length_mm = cells->number_or("periosteum_seed_length_mm", c.periosteum_seed_length_mm);
    c.seed_layer_spacing = cells->int_or("seed_layer_spacing", c.seed_layer_spacing);
    c.seed_cortical_end_faces = cells->boolean_or("seed_cortical_end_faces", c.seed_cortical_end_faces);
    c.marrow_cells_migrate_only = cells->boolean_or("marrow_cells_migrate_only", c.marrow_cells_migrate_only);
  }

  const StrictTable plate = root.table("plate");
  s.plate.width_mm = plate.number("width_mm");
  s.plate.thickness_mm = plate.number("thickness_mm");
  s.plate.length_mm = plate.number("length_mm");
  s.plate.gap_mm = plate.number("gap_mm");

  const StrictTable screws = root.table("screws");
  s.screws.count_per_segment = whole(screws, "count_per_segment");
  s.screws.diameter_mm = screws.number("diameter_mm");
  s.screws.positions_mm = screws.numbers("positions_mm", 0, std::numeric_limits<std::size_t>::max());

  const StrictTable mats = root.table("materials");
  s.materials.granulation = read_material(mats.table("granulation"));
  s.materials.fibrous = read_material(mats.table("fibrous"));
  s.materials.cartilage = read_material(mats.table("cartilage"));
  s.materials.immature_bone = read_material(mats.table("immature_bone"));
  s.materials.mature_bone = read_material(mats.table("mature_bone"));
  s.materials.cortical_bone = read_material(mats.table("cortical_bone"));
  s.materials.marrow = read_material(mats.table("marrow"));
  s.materials.titanium = read_material(mats.table("titanium"));
  s.materials.steel = read_material(mats.table("steel"));

  const StrictTable load = root.table("load");
  s.load.axial_N = load.number("axial_N");
  s.load.moment_Nmm = load.number("moment_Nmm");
  const auto axis = load.numbers("moment_axis", 2, 2);
  s.load.moment_axis = {axis[0], axis[1], 0.0};

  const StrictTable mesh = root.table("mesh");
  s.mesh.lattice_mm = mesh.number("lattice_mm");
  s.mesh.fe_factor = whole(mesh, "fe_factor");
  s.mesh.margin_mm = mesh.number("margin_mm");
  s.mesh.grid_multiple = whole(mesh, "grid_multiple");
  return s;
}

nlohmann::json material_json(const SiteMaterial& m) {
  nlohmann::json j{{"youngs_MPa", m.youngs_MPa}, {"poisson", m.poisson}};
  if (m.porosity > 0 || m.permeability_mm4_per_Ns > 0 || m.grain_bulk_MPa > 0 || m.fluid_bulk_MPa > 0) {
    j["permeability_m4_per_Ns"] = m.permeability_mm4_per_Ns / kM4ToMm4;
    j["porosity"] = m.porosity;
    j["grain_bulk_MPa"] = m.grain_bulk_MPa;
    j["fluid_bulk_MPa"] = m.fluid_bulk_MPa;
  }
  return j;
}

/// Refuses a violation of the spec with the file's key and text (StrictTable::refuse). The spec's
/// keys are the file's dotted keys, except the permeability, which the spec holds in mm^4/(N s).
[[noreturn]] void fail_on(const StrictTable& root, const core::Violation& v) {
  std::string key = v.key, value = v.value;
  const std::string spec_unit = "permeability_mm4_per_Ns";
  if (key.size() > spec_unit.size() && key.ends_with("." + spec_unit)) {
    key.replace(key.size() - spec_unit.size(), spec_unit.size(), "permeability_m4_per_Ns");
    value = core::format_number(std::stod(v.value) / kM4ToMm4);
  }
  root.refuse(key, value, v.rule);
}

DefectSpec finish(const StrictDocument& doc) {
  DefectSpec s = read(doc);
  doc.finish();
  if (const core::Violation v = s.validate(); !v.ok()) fail_on(doc.root(), v);
  return s;
}
}  // namespace

defect::DefectSpec load_defect(const std::string& path) { return finish(StrictDocument::from_file(path)); }

defect::DefectSpec parse_defect(const std::string& text, const std::string& name) {
  return finish(StrictDocument::from_string(text, name));
}

nlohmann::json defect_to_json(const defect::DefectSpec& s) {
  nlohmann::json j;
  j["schema_version"] = 1;
  j["name"] = s.name;
  j["description"] = s.description;
  j["bone"] = {{"outer_diameter_mm", s.bone_outer_diameter_mm},
               {"inner_diameter_mm", s.bone_inner_diameter_mm},
               {"distal_segment_mm", s.distal_segment_mm},
               {"proximal_segment_mm", s.proximal_segment_mm},
               {"marrow", s.marrow}};
  j["defect"] = {{"length_mm", s.defect_length_mm}};
  j["scaffold"] = {{"diameter_mm", s.scaffold_diameter_mm},
                   {"height_mm", s.scaffold_height_mm},
                   {"offset_mm", s.scaffold_offset_mm}};
  j["callus"] = {{"thickness_mm", s.callus_thickness_mm}, {"overlap_mm", s.callus_overlap_mm}};
  j["cells"] = {{"seed_marrow", s.cells.seed_marrow},
                {"marrow_seed_depth_mm", s.cells.marrow_seed_depth_mm},
                {"seed_periosteum", s.cells.seed_periosteum},
                {"periosteum_seed_length_mm", s.cells.periosteum_seed_length_mm},
                {"seed_layer_spacing", s.cells.seed_layer_spacing},
                {"seed_cortical_end_faces", s.cells.seed_cortical_end_faces},
                {"marrow_cells_migrate_only", s.cells.marrow_cells_migrate_only}};
  j["plate"] = {{"width_mm", s.plate.width_mm},
                {"thickness_mm", s.plate.thickness_mm},
                {"length_mm", s.plate.length_mm},
                {"gap_mm", s.plate.gap_mm}};
  j["screws"] = {{"count_per_segment", s.screws.count_per_segment},
                 {"diameter_mm", s.screws.diameter_mm},
                 {"positions_mm", s.screws.positions_mm}};
  const auto& m = s.materials;
  j["materials"] = {{"granulation", material_json(m.granulation)},
                    {"fibrous", material_json(m.fibrous)},
                    {"cartilage", material_json(m.cartilage)},
                    {"immature_bone", material_json(m.immature_bone)},
                    {"mature_bone", material_json(m.mature_bone)},
                    {"cortical_bone", material_json(m.cortical_bone)},
                    {"marrow", material_json(m.marrow)},
                    {"titanium", material_json(m.titanium)},
                    {"steel", material_json(m.steel)}};
  j["load"] = {{"axial_N", s.load.axial_N},
               {"moment_Nmm", s.load.moment_Nmm},
               {"moment_axis", {s.load.moment_axis[0], s.load.moment_axis[1]}}};
  j["mesh"] = {{"lattice_mm", s.mesh.lattice_mm},
               {"fe_factor", s.mesh.fe_factor},
               {"margin_mm", s.mesh.margin_mm},
               {"grid_multiple", s.mesh.grid_multiple}};
  return j;
}

}  // namespace fgs::io
