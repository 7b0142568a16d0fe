#include "io/defect_io.hpp"

#include "core/error.hpp"
#include "io/strict_toml.hpp"

namespace fgs::io {

namespace {
using defect::DefectSpec;
using defect::SiteMaterial;

// 1 m^4/(N s) = 1e12 mm^4/(N s).
constexpr double kM4ToMm4 = 1e12;

const Range kPositive{0.0, 1e300, true};
const Range kNonNegative{0.0, 1e300};

SiteMaterial read_material(const StrictTable& t) {
  SiteMaterial m;
  m.youngs_MPa = t.number("youngs_MPa", kPositive);
  m.poisson = t.number("poisson", {0.0, 0.4999});
  // A poroelastic material gives all four fluid keys; a solid (titanium, steel) gives none.
  const bool fluid = t.has("porosity") || t.has("permeability_m4_per_Ns") || t.has("grain_bulk_MPa") ||
                     t.has("fluid_bulk_MPa");
  if (fluid) {
    m.permeability_mm4_per_Ns = t.number("permeability_m4_per_Ns", kNonNegative) * kM4ToMm4;
    m.porosity = t.number("porosity", {0.0, 0.999});
    m.grain_bulk_MPa = t.number("grain_bulk_MPa", kPositive);
    m.fluid_bulk_MPa = t.number("fluid_bulk_MPa", kPositive);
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
  s.bone_outer_diameter_mm = bone.number("outer_diameter_mm", kPositive);
  s.bone_inner_diameter_mm = bone.number("inner_diameter_mm", kPositive);
  s.distal_segment_mm = bone.number("distal_segment_mm", kPositive);
  s.proximal_segment_mm = bone.number("proximal_segment_mm", kPositive);
  if (!bone.has("marrow")) bone.fail("marrow", "", "is required (a boolean)");
  s.marrow = bone.boolean_or("marrow", true);

  s.defect_length_mm = root.table("defect").number("length_mm", kPositive);

  const StrictTable sc = root.table("scaffold");
  s.scaffold_diameter_mm = sc.number("diameter_mm", kPositive);
  s.scaffold_height_mm = sc.number("height_mm", kPositive);
  s.scaffold_offset_mm = sc.number("offset_mm", kNonNegative);

  const StrictTable callus = root.table("callus");
  s.callus_thickness_mm = callus.number("thickness_mm", kNonNegative);
  s.callus_overlap_mm = callus.number("overlap_mm", kNonNegative);

  const StrictTable plate = root.table("plate");
  s.plate.width_mm = plate.number("width_mm", kPositive);
  s.plate.thickness_mm = plate.number("thickness_mm", kPositive);
  s.plate.length_mm = plate.number("length_mm", kPositive);
  s.plate.gap_mm = plate.number("gap_mm", kNonNegative);

  const StrictTable screws = root.table("screws");
  s.screws.count_per_segment = int(screws.integer("count_per_segment", {0, 20}));
  s.screws.diameter_mm = screws.number("diameter_mm", kPositive);
  s.screws.positions_mm = screws.numbers("positions_mm", 0, 20, kPositive);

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
  s.load.axial_N = load.number("axial_N", kNonNegative);
  s.load.moment_Nmm = load.number("moment_Nmm", kNonNegative);
  const auto axis = load.numbers("moment_axis", 2, 2, {-1e6, 1e6});
  s.load.moment_axis = {axis[0], axis[1], 0.0};

  const StrictTable mesh = root.table("mesh");
  s.mesh.lattice_mm = mesh.number("lattice_mm", {0.0, 10.0, true});
  s.mesh.fe_factor = int(mesh.integer("fe_factor", {1, 64}));
  s.mesh.margin_mm = mesh.number("margin_mm", {0.0, 100.0});
  s.mesh.grid_multiple = int(mesh.integer("grid_multiple", {1, 1024}));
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

DefectSpec finish(const StrictDocument& doc) {
  DefectSpec s = read(doc);
  doc.finish();
  // Consistency rules come from the spec; name the file they were read from.
  if (const core::Violation v = s.validate(); !v.ok()) throw core::InputError(doc.file(), v.key, v.value, v.rule);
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
