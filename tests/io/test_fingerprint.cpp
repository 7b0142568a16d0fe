// The fingerprints that key the study cache must see every field of a design and of a defect: a field
// they missed would serve a stale result for an edited input. Every numeric value of a design file and
// of the defect file is perturbed in turn; each perturbation that still parses must change the
// fingerprint.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <sstream>

#include "core/error.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"
#include "io/run_folder.hpp"

using namespace fgs;
namespace fs = std::filesystem;

namespace {

/// Each "key = number" (or "key = [numbers]") line of `text` with its first number changed, as
/// (line number, perturbed text).
std::vector<std::pair<int, std::string>> perturbations(const std::string& text) {
  std::vector<std::pair<int, std::string>> out;
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  const std::regex number_line(R"(^(\s*[a-z_A-Z0-9]+\s*=\s*\[?\s*)(-?[0-9][0-9.eE+-]*)(.*)$)");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (lines[i].rfind("schema_version", 0) == 0 || !std::regex_match(lines[i], m, number_line))
      continue;
    const bool integer = m[2].str().find_first_of(".eE") == std::string::npos;
    const double v = std::stod(m[2].str());
    char changed[64];
    if (integer) std::snprintf(changed, sizeof changed, "%d", static_cast<int>(v) + 1);
    else std::snprintf(changed, sizeof changed, "%.17g", v * 1.01 + 1e-3);
    std::string t;
    for (std::size_t j = 0; j < lines.size(); ++j)
      t += (j == i ? m[1].str() + changed + m[3].str() : lines[j]) + "\n";
    out.emplace_back(static_cast<int>(i + 1), t);
  }
  return out;
}

}  // namespace

TEST(Fingerprint, EveryDesignValueChangesTheDesignFingerprint) {
  for (const char* name : {"axial_type2", "radial_type1", "axial_type1"}) {
    const geometry::Design d =
        io::load_design((fs::path(FGS_SOURCE_DIR) / "designs" / (std::string(name) + ".toml")).string());
    // The canonical text holds every field, so each of its lines is a field to perturb.
    const std::string text = io::design_to_toml(d);
    const std::string base = geometry::fingerprint(d);
    int checked = 0;
    for (const auto& [line, changed] : perturbations(text)) {
      geometry::Design p;
      try {
        p = io::parse_design(changed, "perturbed.toml");
      } catch (const core::InputError&) {
        continue;  // out of range after the change: not a design
      }
      ++checked;
      EXPECT_NE(geometry::fingerprint(p), base) << name << " line " << line << " of:\n" << text;
    }
    EXPECT_GE(checked, 8) << name;
  }
}

TEST(Fingerprint, EveryDefectValueChangesTheDefectFingerprint) {
  const std::string text =
      io::read_file(fs::path(FGS_SOURCE_DIR) / "designs" / "defects" / "ovine_femur_30mm.toml");
  const defect::DefectSpec spec = io::parse_defect(text, "defect.toml");
  const std::string base = defect::fingerprint(spec);
  int checked = 0;
  for (const auto& [line, changed] : perturbations(text)) {
    defect::DefectSpec p;
    try {
      p = io::parse_defect(changed, "perturbed.toml");
    } catch (const core::InputError&) {
      continue;
    }
    ++checked;
    EXPECT_NE(defect::fingerprint(p), base) << "line " << line;
  }
  EXPECT_GE(checked, 40);
  // The name and description are labels, not model inputs.
  defect::DefectSpec renamed = spec;
  renamed.name = "other";
  renamed.description = "other";
  EXPECT_EQ(defect::fingerprint(renamed), base);
}
