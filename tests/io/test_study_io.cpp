#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/csv.hpp"
#include "io/design_io.hpp"
#include "io/run_folder.hpp"
#include "io/study_io.hpp"
#include "study/candidates.hpp"

using namespace fgs;
namespace fs = std::filesystem;

namespace {
const fs::path kStudies = fs::path(FGS_SOURCE_DIR) / "designs" / "studies";

std::string read(const fs::path& p) { return io::read_file(p); }

/// The axial study's text with one line replaced (for error tests).
std::string axial_with(const std::string& from, const std::string& to) {
  std::string text = read(kStudies / "femur_axial.toml");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    io::parse_study(text, "s.toml", kStudies);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StudyIo, ProvidedStudiesLoad) {
  const study::Study axial = io::load_study((kStudies / "femur_axial.toml").string());
  EXPECT_EQ(axial.name, "femur_axial");
  ASSERT_EQ(axial.variables.size(), 3u);
  EXPECT_EQ(axial.variables[0].key, "profile.axial.pore_start_mm");
  EXPECT_EQ(axial.objectives, (std::vector<std::string>{"ingrowth", "peak_von_mises"}));
  ASSERT_EQ(axial.constraints.size(), 1u);
  EXPECT_EQ(*axial.constraints[0].max, 100.0);
  EXPECT_EQ(axial.fidelity.fidelity.horizon_days, 60);
  ASSERT_TRUE(axial.final_fidelity);
  EXPECT_EQ(axial.final_fidelity->fidelity.horizon_days, 150);
  EXPECT_EQ(axial.base.profile.axial.shape, geometry::Shape::kPower);
  EXPECT_EQ(axial.references.size(), 3u);

  const study::Study combined = io::load_study((kStudies / "femur_axial_radial.toml").string());
  EXPECT_EQ(combined.base.profile.family, geometry::ProfileFamily::kAxialRadial);
  EXPECT_EQ(combined.references.size(), 6u);
  EXPECT_EQ(combined.pareto.method, search::Scalarisation2::kEpsilonConstraint);
  EXPECT_DOUBLE_EQ(combined.base.closure.target_porosity, 0.45);
  EXPECT_EQ(search::initial_sample_count(combined.pareto, combined.variables.size()), 7);  // 2 * variables + 1
  EXPECT_EQ(combined.pareto.seed, combined.search.seed);
}

TEST(StudyIo, InitialSamplesKeyIsStrict) {
  const auto with = [](const std::string& line) { return axial_with("[pareto]", "[pareto]\n" + line); };
  EXPECT_EQ(io::parse_study(with("initial_samples = 4"), "s.toml", kStudies).pareto.initial_samples, 4);
  EXPECT_EQ(io::parse_study(with("initial_samples = 0"), "s.toml", kStudies).pareto.initial_samples, 0);
  // -1 is ParetoOptions' "automatic" (2 * variables + 1), the same as leaving the key out.
  const study::Study automatic = io::parse_study(with("initial_samples = -1"), "s.toml", kStudies);
  EXPECT_EQ(search::initial_sample_count(automatic.pareto, automatic.variables.size()),
            2 * static_cast<int>(automatic.variables.size()) + 1);
  EXPECT_NE(error_of(with("initial_samples = -2")).find("initial_samples"), std::string::npos);
  EXPECT_NE(error_of(with("initial_samples = 20000")).find("initial_samples"), std::string::npos);
  EXPECT_NE(error_of(with("initial_samples = 2.5")).find("initial_samples"), std::string::npos);
}

TEST(StudyIo, VariablesMapOntoTheDesign) {
  const study::Study s = io::load_study((kStudies / "femur_axial.toml").string());
  const std::vector<double> x = {2.1, 0.7, 1.5};
  const geometry::Design d = study::apply_variables(s, x);
  EXPECT_EQ(d.profile.axial.start, 2.1);
  EXPECT_EQ(d.profile.axial.end, 0.7);
  EXPECT_EQ(d.profile.axial.exponent, 1.5);
  EXPECT_EQ(study::variable_values(s, d), x);
}

TEST(StudyIo, ErrorsNameKeyAndRule) {
  EXPECT_NE(error_of(axial_with("name = \"ingrowth\"", "name = \"bone\"")).find("registered objective"),
            std::string::npos);
  EXPECT_NE(error_of(axial_with("key = \"profile.axial.exponent\"", "key = \"lattice.cell_mm\""))
                .find("closure variable"),
            std::string::npos);
  EXPECT_NE(error_of(axial_with("key = \"profile.axial.exponent\"", "key = \"profile.radial.exponent\""))
                .find("design key"),
            std::string::npos);
  EXPECT_NE(error_of(axial_with("upper = 3.0", "upper = 0.1")).find("upper > lower"), std::string::npos);
  EXPECT_NE(error_of(axial_with("horizon_days = 60", "horizon_days = 60\ncolour = 1")).find("colour"),
            std::string::npos);
  EXPECT_NE(error_of(axial_with("algorithm = \"cobyla\"", "algorithm = \"simplex\"")).find("algorithm"),
            std::string::npos);
  EXPECT_NE(error_of(axial_with("fe_element_mm = 1.0", "fe_element_mm = 0.25")).find("integer multiple"),
            std::string::npos);
  EXPECT_EQ(error_of(read(kStudies / "femur_axial.toml")), "");
}

TEST(StudyIo, CacheKeyFollowsTheDefectFileContentAndTheModelVersion) {
  // The key is built from what the defect file says, read when the study is read.
  const fs::path dir = fs::path(FGS_BINARY_DIR) / "test-study-io" / "defect-edit";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string defect_text =
      read(fs::path(FGS_SOURCE_DIR) / "designs" / "defects" / "ovine_femur_30mm.toml");
  auto write_text = [](const fs::path& p, const std::string& t) { std::ofstream(p) << t; };
  write_text(dir / "defect.toml", defect_text);
  std::string study_text = read(kStudies / "femur_axial.toml");
  const std::string defect_line = "defect = \"../defects/ovine_femur_30mm.toml\"";
  ASSERT_NE(study_text.find(defect_line), std::string::npos);
  study_text.replace(study_text.find(defect_line), defect_line.size(),
                     "defect = \"" + (dir / "defect.toml").string() + "\"");
  const study::Study before = io::parse_study(study_text, "s.toml", kStudies);
  const geometry::Design d = study::apply_variables(before, std::vector<double>{2.0, 0.8, 1.0});
  const std::string key_before = study::study_cache_key(before, &d, {}, before.fidelity);

  std::string doubled = defect_text;
  const std::string load_line = "axial_N = 1372.0";
  ASSERT_NE(doubled.find(load_line), std::string::npos);
  doubled.replace(doubled.find(load_line), load_line.size(), "axial_N = 2744.0");
  write_text(dir / "defect.toml", doubled);
  const study::Study after = io::parse_study(study_text, "s.toml", kStudies);
  EXPECT_EQ(after.defect.load.axial_N, 2744.0);
  EXPECT_NE(study::study_cache_key(after, &d, {}, after.fidelity), key_before);

  // Records written by another model version are recognised as such (reported, never used).
  study::Study other = before;
  other.model_version = "0-old";
  EXPECT_TRUE(study::is_foreign_cache_key(before, study::study_cache_key(other, &d, {}, other.fidelity)));
  EXPECT_FALSE(study::is_foreign_cache_key(before, key_before));
  EXPECT_TRUE(study::is_foreign_cache_key(before, "design:0123abcd"));  // a key of the format before
}

TEST(StudyIo, BayesTableIsStrictAndOnlyWithTheBayesMethod) {
  const study::Study d = io::load_study((kStudies / "femur_poroelastic.toml").string());
  EXPECT_EQ(d.front_method, study::FrontMethod::kBayes);
  EXPECT_EQ(d.bayes.max_evaluations, 24);
  EXPECT_EQ(d.bayes.batch_size, 2);
  EXPECT_EQ(d.bayes.acquisition, search::Acquisition::kEhvi);
  EXPECT_EQ(d.objectives, (std::vector<std::string>{"ingrowth", "p99_von_mises"}));
  EXPECT_EQ(d.fidelity.fidelity.stimulus, evaluate::StimulusModel::kPoroelastic);
  EXPECT_DOUBLE_EQ(d.fidelity.fidelity.stress_mm(), 0.5);
  EXPECT_EQ(d.references.size(), 6u);

  const std::string text = read(kStudies / "femur_poroelastic.toml");
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  };
  // A wrong key is refused by name; a broken rule names the key, the value and the rule.
  EXPECT_NE(error_of(with("batch_size = 2", "batch = 2")).find("batch"), std::string::npos);
  const std::string zero = error_of(with("batch_size = 2", "batch_size = 0"));
  EXPECT_NE(zero.find("batch_size"), std::string::npos) << zero;
  EXPECT_NE(zero.find("[1, 1000]"), std::string::npos) << zero;
  EXPECT_NE(error_of(with("acquisition = \"ehvi\"", "acquisition = \"ucb\"")).find("acquisition"),
            std::string::npos);
  EXPECT_NE(error_of(with("method = \"bayes\"", "method = \"epsilon\"")).find("[bayes]"),
            std::string::npos);
  EXPECT_NE(error_of(with("stress_element_mm = 0.5", "stress_element_mm = 0.35")).find("stress_element_mm"),
            std::string::npos);
}
