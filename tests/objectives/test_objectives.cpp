#include <gtest/gtest.h>

#include <cmath>

#include "objectives/objective.hpp"

using namespace fgs::objectives;
using fgs::evaluate::Evaluation;

namespace {
Evaluation sample() {
  Evaluation e;
  e.horizon_days = 4;
  e.ingrowth_percent = {0, 1, 3, 6, 10};
  e.immature_percent = {0, 2, 2, 1, 0.5};
  e.peak_von_mises_MPa = 150;
  e.p99_von_mises_MPa = 80;
  e.p999_von_mises_MPa = 110;
  e.porosity_target = 0.45;
  e.porosity_model = 0.452;
  e.porosity_voxel = 0.4437;
  return e;
}
double value(const std::string& name, const Evaluation& e) {
  const Objective* o = find_objective(name);
  EXPECT_NE(o, nullptr) << name;
  return o ? o->compute(e) : NAN;
}
}  // namespace

TEST(Objectives, RequiredOnesAreRegisteredWithUnitAndSense) {
  for (const char* name : {"ingrowth", "ingrowth_auc", "peak_von_mises", "p99_von_mises",
                           "p999_von_mises", "porosity_error", "immature_bone"}) {
    const Objective* o = find_objective(name);
    ASSERT_NE(o, nullptr) << name;
    EXPECT_FALSE(o->unit.empty());
    EXPECT_FALSE(o->description.empty());
    EXPECT_TRUE(o->compute);
  }
  EXPECT_EQ(find_objective("ingrowth")->sense, Sense::kMaximise);
  EXPECT_EQ(find_objective("peak_von_mises")->sense, Sense::kMinimise);
  EXPECT_EQ(find_objective("nonexistent"), nullptr);
  const auto names = objective_names();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

TEST(Objectives, ValuesFromAnEvaluation) {
  const Evaluation e = sample();
  EXPECT_DOUBLE_EQ(value("ingrowth", e), 10);
  // Trapezoid over days 0..4: 0.5 + 2 + 4.5 + 8 = 15.
  EXPECT_DOUBLE_EQ(value("ingrowth_auc", e), 15);
  EXPECT_DOUBLE_EQ(value("peak_von_mises", e), 150);
  EXPECT_DOUBLE_EQ(value("p99_von_mises", e), 80);
  EXPECT_DOUBLE_EQ(value("p999_von_mises", e), 110);
  EXPECT_NEAR(value("porosity_error", e), 0.63, 1e-12);  // voxel count preferred
  EXPECT_DOUBLE_EQ(value("immature_bone", e), 0.5);
}

TEST(Objectives, LinearIngrowthHasAnalyticArea) {
  Evaluation e;
  e.horizon_days = 150;
  for (int d = 0; d <= 150; ++d) e.ingrowth_percent.push_back(0.5 * d);
  EXPECT_NEAR(value("ingrowth_auc", e), 0.5 * 0.5 * 150 * 150, 1e-9);  // trapezoid exact on a line
}

TEST(Objectives, MissingDataGivesNaN) {
  Evaluation e;
  EXPECT_TRUE(std::isnan(value("ingrowth", e)));
  EXPECT_TRUE(std::isnan(value("ingrowth_auc", e)));
  EXPECT_TRUE(std::isnan(value("porosity_error", e)));
  e.porosity_model = 0.46;  // no voxel count: the model's porosity is used
  EXPECT_NEAR(value("porosity_error", e), 1.0, 1e-12);
}

TEST(Objectives, MinimisedFormFlipsMaximised) {
  EXPECT_DOUBLE_EQ(as_minimised(*find_objective("ingrowth"), 12), -12);
  EXPECT_DOUBLE_EQ(as_minimised(*find_objective("peak_von_mises"), 12), 12);
}
