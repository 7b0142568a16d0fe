// Design files: the shipped designs load, save/load round-trips exactly, bad input gives one error
// naming file, key, value and rule.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/design_io.hpp"

using namespace fgs;
using namespace fgs::geometry;

namespace {

const char* kGood = R"(schema_version = 1
name = "t"

[envelope]
diameter_mm = 21.0
height_mm = 30.0

[lattice]
type = "cubic_square"
grading = "strut"
cell_mm = 3.4

[profile]
family = "axial"

[profile.axial]
mode = "symmetric"
shape = "cosine"
pore_start_mm = 0.65
pore_end_mm = 2.55

[closure]
variable = "cell_size"
)";

/// The error parse_design throws for `text` (fails the test if it does not throw).
core::InputError error_of(const std::string& text) {
  try {
    io::parse_design(text, "bad.toml");
  } catch (const core::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return core::InputError("", "", "", "");
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

}  // namespace

TEST(DesignIo, ShippedDesignsLoadAndRoundTrip) {
  const std::filesystem::path dir = std::filesystem::path(FGS_SOURCE_DIR) / "designs";
  int n = 0;
  for (const char* name : {"axial_uniform", "axial_type1", "axial_type2", "radial_uniform", "radial_type1",
                           "radial_type2"}) {
    const Design d = io::load_design((dir / (std::string(name) + ".toml")).string());
    EXPECT_EQ(d.name, name);
    EXPECT_EQ(d.envelope.diameter_mm, 21.0);
    EXPECT_EQ(d.envelope.height_mm, 30.0);
    EXPECT_EQ(d.closure.target_porosity, 0.45);
    const std::string text = io::design_to_toml(d);
    const Design back = io::parse_design(text, "saved.toml");
    EXPECT_EQ(io::design_to_toml(back), text);
    ++n;
  }
  EXPECT_EQ(n, 6);
}

TEST(DesignIo, RoundTripKeepsEveryValue) {
  Design d;
  d.name = "odd \"name\"";
  d.description = "line one\nline two";
  d.envelope = {19.123456789012345, 27.5, 3.25};
  d.profile.family = ProfileFamily::kAxialRadial;
  d.profile.scale = 1.0 / 3.0;
  d.profile.axial_mode = AxialMode::kMonotone;
  d.profile.axial = {Shape::kPiecewise, 0, 0, 2.0, {0.0, 0.25, 1.0}, {0.7, 1.9, 1.1}};
  d.profile.radial = {Shape::kPower, 1.2, 0.8, 2.75, {}, {}};
  d.lattice = {LatticeType::kCubicRound, Grading::kStrut, 2.9876543210987654, 0.5, 0.0};
  d.closure = {ClosureVariable::kPoreScale, 0.5, 0.25, 0.35, 0.0123};
  const Design b = io::parse_design(io::design_to_toml(d), "x.toml");
  EXPECT_EQ(b.name, d.name);
  EXPECT_EQ(b.description, d.description);
  EXPECT_EQ(b.envelope.diameter_mm, d.envelope.diameter_mm);
  EXPECT_EQ(b.envelope.inner_diameter_mm, d.envelope.inner_diameter_mm);
  EXPECT_EQ(b.profile.scale, d.profile.scale);
  EXPECT_EQ(b.profile.axial_mode, d.profile.axial_mode);
  EXPECT_EQ(b.profile.axial.s, d.profile.axial.s);
  EXPECT_EQ(b.profile.axial.values, d.profile.axial.values);
  EXPECT_EQ(b.profile.radial.start, d.profile.radial.start);
  EXPECT_EQ(b.profile.radial.exponent, d.profile.radial.exponent);
  EXPECT_EQ(b.lattice.type, d.lattice.type);
  EXPECT_EQ(b.lattice.cell_mm, d.lattice.cell_mm);
  EXPECT_EQ(b.closure.variable, d.closure.variable);
  EXPECT_EQ(b.closure.min_pore_mm, d.closure.min_pore_mm);
  EXPECT_EQ(b.closure.model_offset, d.closure.model_offset);
  // TPMS with graded cells.
  Design g;
  g.lattice = {LatticeType::kGyroid, Grading::kCell, 1.0, 0.5, 0.1234567};
  g.closure.variable = ClosureVariable::kLevel;
  EXPECT_EQ(io::parse_design(io::design_to_toml(g), "g.toml").lattice.level, 0.1234567);
}

TEST(DesignIo, ErrorsNameFileKeyValueAndRule) {
  // Unknown key.
  auto e = error_of(replace(kGood, "cell_mm = 3.4", "cell_mm = 3.4\ncel_size = 2"));
  EXPECT_EQ(e.file(), "bad.toml");
  EXPECT_EQ(e.key(), "lattice.cel_size");
  EXPECT_NE(std::string(e.what()).find("unknown"), std::string::npos) << e.what();
  // Wrong type.
  e = error_of(replace(kGood, "cell_mm = 3.4", "cell_mm = \"big\""));
  EXPECT_EQ(e.key(), "lattice.cell_mm");
  EXPECT_NE(std::string(e.what()).find("big"), std::string::npos) << e.what();
  // Out of range.
  e = error_of(replace(kGood, "diameter_mm = 21.0", "diameter_mm = -21.0"));
  EXPECT_EQ(e.key(), "envelope.diameter_mm");
  EXPECT_NE(std::string(e.what()).find("-21"), std::string::npos) << e.what();
  e = error_of(replace(kGood, "variable = \"cell_size\"", "variable = \"cell_size\"\ntarget_porosity = 1.2"));
  EXPECT_EQ(e.key(), "closure.target_porosity");
  // Not one of the allowed names.
  e = error_of(replace(kGood, "\"cosine\"", "\"sine\""));
  EXPECT_EQ(e.key(), "profile.axial.shape");
  // Missing required key and table.
  e = error_of(replace(kGood, "pore_end_mm = 2.55\n", ""));
  EXPECT_EQ(e.key(), "profile.axial.pore_end_mm");
  e = error_of(replace(kGood, "[closure]\nvariable = \"cell_size\"\n", ""));
  EXPECT_EQ(e.key(), "closure");
  // Keys that do not belong to the chosen options.
  e = error_of(replace(kGood, "cell_mm = 3.4", "cell_mm = 3.4\nlevel = 0.2"));
  EXPECT_EQ(e.key(), "lattice.level");
  e = error_of(replace(kGood, "family = \"axial\"", "family = \"uniform\""));
  EXPECT_EQ(e.key(), "profile.pore_mm");
  // Cross-field rules from geometry::validate.
  e = error_of(replace(kGood, "variable = \"cell_size\"", "variable = \"level\""));
  EXPECT_EQ(e.key(), "closure.variable");
  EXPECT_NE(std::string(e.what()).find("gyroid"), std::string::npos) << e.what();
  e = error_of(replace(kGood, "height_mm = 30.0", "height_mm = 30.0\ninner_diameter_mm = 22.0"));
  EXPECT_EQ(e.key(), "envelope.inner_diameter_mm");
  // Schema version.
  e = error_of(replace(kGood, "schema_version = 1", "schema_version = 2"));
  EXPECT_EQ(e.key(), "schema_version");
  e = error_of(replace(kGood, "schema_version = 1\n", ""));
  EXPECT_EQ(e.key(), "schema_version");
  // Missing file.
  try {
    io::load_design("no/such/design.toml");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const core::InputError& err) {
    EXPECT_EQ(err.file(), "no/such/design.toml");
  }
}

TEST(DesignIo, ControlCharactersInTextRoundTrip) {
  // A DEL (U+007F) in the description was written raw into solved designs, which TOML forbids: the
  // design.toml of `generate` did not load again (the round trip the design fuzz target checks).
  std::string text = fgs::io::design_to_toml(fgs::io::parse_design(
      "schema_version = 1\nname = \"d\"\ndescription = \"a\\u007Fb\\u0001c\"\n[envelope]\ndiameter_mm = 12.0\n"
      "height_mm = 10.0\n[lattice]\ntype = \"cubic_square\"\ngrading = \"strut\"\ncell_mm = 2.0\n[profile]\n"
      "family = \"uniform\"\npore_mm = 1.0\n[closure]\nvariable = \"cell_size\"\n",
      "d.toml"));
  const auto again = fgs::io::parse_design(text, "again.toml");
  EXPECT_EQ(again.description, "a\x7f" "b\x01" "c");
  EXPECT_EQ(fgs::io::design_to_toml(again), text);
}
