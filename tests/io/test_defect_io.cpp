#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.hpp"
#include "io/defect_io.hpp"

namespace {
const std::string kDefault = std::string(FGS_SOURCE_DIR) + "/designs/defects/ovine_femur_30mm.toml";

std::string default_text() {
  std::ifstream in(kDefault);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The default file with one line replaced (regex on the whole text), parsed; "" or the error message.
std::string error_after(const std::string& pattern, const std::string& replacement) {
  const std::string text = std::regex_replace(default_text(), std::regex(pattern), replacement,
                                              std::regex_constants::format_first_only);
  EXPECT_NE(text, default_text()) << pattern;
  try {
    fgs::io::parse_defect(text, "d.toml");
  } catch (const fgs::core::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(DefectIo, DefaultFileHoldsThePapersCase) {
  const fgs::defect::DefectSpec s = fgs::io::load_defect(kDefault);
  EXPECT_EQ(s.name, "ovine_femur_30mm");
  EXPECT_EQ(s.bone_outer_diameter_mm, 21.0);
  EXPECT_EQ(s.bone_inner_diameter_mm, 15.0);
  EXPECT_EQ(s.defect_length_mm, 30.0);
  EXPECT_EQ(s.scaffold_diameter_mm, 21.0);
  EXPECT_EQ(s.scaffold_height_mm, 30.0);
  EXPECT_EQ(s.load.axial_N, 1372.0);
  EXPECT_EQ(s.load.moment_Nmm, 17125.0);
  EXPECT_EQ(s.load.moment_axis[0], -1.0);
  EXPECT_EQ(s.screws.count_per_segment, 2);
  EXPECT_EQ(s.mesh.lattice_mm, 0.1);
  // Table 1 with permeability converted from m^4/(N s) to mm^4/(N s).
  EXPECT_EQ(s.materials.granulation.youngs_MPa, 0.2);
  EXPECT_NEAR(s.materials.granulation.permeability_mm4_per_Ns, 1e-2, 1e-17);
  EXPECT_NEAR(s.materials.mature_bone.permeability_mm4_per_Ns, 0.37, 1e-15);
  EXPECT_NEAR(s.materials.cortical_bone.permeability_mm4_per_Ns, 1e-5, 1e-19);
  EXPECT_EQ(s.materials.cartilage.grain_bulk_MPa, 3700.0);
  EXPECT_EQ(s.materials.titanium.youngs_MPa, 104000.0);
  EXPECT_EQ(s.materials.titanium.porosity, 0.0);
  EXPECT_EQ(s.materials.steel.poisson, 0.305);
}

TEST(DefectIo, StrictErrorsNameFileKeyValueAndRule) {
  EXPECT_EQ(error_after("gap_mm = 1.0", "gap_mm = 1.0\ncolour = 'red'"),
            "d.toml: key 'plate.colour' = \"red\": unknown key");
  EXPECT_EQ(error_after("outer_diameter_mm = 21.0", "outer_diameter_mm = -21.0"),
            "d.toml: key 'bone.outer_diameter_mm' = -21: must be > 0");
  EXPECT_EQ(error_after("axial_N = 1372.0", "axial_N = 'heavy'"),
            "d.toml: key 'load.axial_N' = \"heavy\": must be a number");
  EXPECT_EQ(error_after("count_per_segment = 2", "count_per_segment = 2.5"),
            "d.toml: key 'screws.count_per_segment' = 2.5: must be an integer");
  // Consistency rules of the spec carry the file name too.
  EXPECT_EQ(error_after("offset_mm = 0.0", "offset_mm = 2.0"),
            "d.toml: key 'scaffold.height_mm' = 30: scaffold.offset_mm + height_mm must be <= defect.length_mm");
  EXPECT_EQ(error_after("positions_mm = \\[4.0, 11.0\\]", "positions_mm = [4.0]"),
            "d.toml: key 'screws.positions_mm' = 1: must have screws.count_per_segment entries");
  EXPECT_NE(error_after("marrow = true", "").find("'bone.marrow'"), std::string::npos);
  EXPECT_NE(error_after("schema_version = 1", "schema_version = 2").find("schema_version"), std::string::npos);
  // A fluid key without the others.
  EXPECT_NE(error_after("youngs_MPa = 104000.0", "youngs_MPa = 104000.0\nporosity = 0.1")
                .find("'materials.titanium.permeability_m4_per_Ns'"),
            std::string::npos);
  EXPECT_THROW(fgs::io::load_defect("no/such/defect.toml"), fgs::core::InputError);
}

TEST(DefectIo, JsonHoldsEveryValueInTheFileLayout) {
  const fgs::defect::DefectSpec s = fgs::io::load_defect(kDefault);
  const nlohmann::json j = fgs::io::defect_to_json(s);
  EXPECT_EQ(j["bone"]["outer_diameter_mm"], 21.0);
  EXPECT_EQ(j["plate"]["gap_mm"], s.plate.gap_mm);
  EXPECT_EQ(j["screws"]["positions_mm"].size(), 2u);
  EXPECT_NEAR(j["materials"]["granulation"]["permeability_m4_per_Ns"].get<double>(), 1e-14, 1e-29);
  EXPECT_FALSE(j["materials"]["titanium"].contains("porosity"));
  EXPECT_EQ(j["load"]["moment_axis"][0], -1.0);
  EXPECT_EQ(j["mesh"]["fe_factor"], 5);
}

TEST(DefectIo, CellSourcesAreOptionalAndCheckedByTheirOwner) {
  const fgs::defect::DefectSpec s = fgs::io::load_defect(kDefault);
  const fgs::abm::CellSources defaults;
  EXPECT_EQ(s.cells.seed_marrow, defaults.seed_marrow);
  EXPECT_EQ(s.cells.marrow_seed_depth_mm, defaults.marrow_seed_depth_mm);
  EXPECT_EQ(s.cells.seed_layer_spacing, defaults.seed_layer_spacing);
  EXPECT_EQ(s.cells.seed_cortical_end_faces, defaults.seed_cortical_end_faces);
  EXPECT_EQ(error_after("seed_layer_spacing = 3", "seed_layer_spacing = 0"),
            "d.toml: key 'cells.seed_layer_spacing' = 0: an integer in [1, 1000]");
  EXPECT_NE(error_after("seed_marrow = true", "seed_marrow = 1").find("'cells.seed_marrow'"), std::string::npos);
  EXPECT_NE(error_after("seed_marrow = true", "seed_marow = true").find("cells.seed_marow"), std::string::npos);
  // Without the table: the owner's defaults.
  const std::string text = std::regex_replace(default_text(), std::regex(R"(\[cells\][^\[]*)"), "");
  ASSERT_EQ(text.find("[cells]"), std::string::npos);
  const fgs::defect::DefectSpec bare = fgs::io::parse_defect(text, "d.toml");
  EXPECT_EQ(bare.cells.marrow_seed_depth_mm, defaults.marrow_seed_depth_mm);
  EXPECT_EQ(fgs::defect::fingerprint(bare), fgs::defect::fingerprint(s));
  // A switch is a model input: it changes the fingerprint (the cache and checkpoint keys).
  fgs::defect::DefectSpec faces = s;
  faces.cells.seed_cortical_end_faces = true;
  EXPECT_NE(fgs::defect::fingerprint(faces), fgs::defect::fingerprint(s));
  EXPECT_EQ(fgs::io::defect_to_json(faces)["cells"]["seed_cortical_end_faces"], true);
}
