#include <gtest/gtest.h>

#include "abm/options.hpp"
#include "abm/rules.hpp"
#include "core/error.hpp"

namespace fgs::abm {
namespace {

TEST(AbmRules, StimulusCombinesShearAndFlow) {
  EXPECT_DOUBLE_EQ(stimulus(0.0375, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(stimulus(0.0, 0.003), 1.0);
  EXPECT_NEAR(stimulus(0.0075, 0.0006), 0.2 + 0.2, 1e-12);
}

TEST(AbmRules, EachStimulusBandGivesItsPhenotype) {
  EXPECT_EQ(phenotype_for(0.0), Phenotype::kResorption);
  EXPECT_EQ(phenotype_for(0.01), Phenotype::kResorption);
  EXPECT_EQ(phenotype_for(0.0101), Phenotype::kMatureBone);
  EXPECT_EQ(phenotype_for(0.3), Phenotype::kMatureBone);
  EXPECT_EQ(phenotype_for(0.53), Phenotype::kMatureBone);
  EXPECT_EQ(phenotype_for(0.531), Phenotype::kImmatureBone);
  EXPECT_EQ(phenotype_for(1.0), Phenotype::kImmatureBone);
  EXPECT_EQ(phenotype_for(1.001), Phenotype::kCartilage);
  EXPECT_EQ(phenotype_for(3.0), Phenotype::kCartilage);
  EXPECT_EQ(phenotype_for(3.001), Phenotype::kFibrous);
  EXPECT_EQ(phenotype_for(1e6), Phenotype::kFibrous);
}

TEST(AbmRules, FavouredCellsAndMatrices) {
  EXPECT_EQ(favoured_cell(Phenotype::kResorption), Cell::kNone);
  EXPECT_EQ(favoured_cell(Phenotype::kMatureBone), Cell::kMatureOsteoblast);
  EXPECT_EQ(favoured_cell(Phenotype::kImmatureBone), Cell::kImmatureOsteoblast);
  EXPECT_EQ(favoured_cell(Phenotype::kCartilage), Cell::kChondrocyte);
  EXPECT_EQ(favoured_cell(Phenotype::kFibrous), Cell::kFibroblast);
  EXPECT_EQ(matrix_of(Cell::kNone), Tissue::kGranulation);
  EXPECT_EQ(matrix_of(Cell::kMsc), Tissue::kGranulation);
  EXPECT_EQ(matrix_of(Cell::kFibroblast), Tissue::kFibrous);
  EXPECT_EQ(matrix_of(Cell::kChondrocyte), Tissue::kCartilage);
  EXPECT_EQ(matrix_of(Cell::kImmatureOsteoblast), Tissue::kImmatureBone);
  EXPECT_EQ(matrix_of(Cell::kMatureOsteoblast), Tissue::kMatureBone);
}

TEST(AbmOptions, JumpsPerDayRoundsDown) {
  AbmOptions o;
  EXPECT_EQ(o.jumps_per_day(0.1), 7);  // 30 um/h x 24 h = 720 um = 7.2 sites
  EXPECT_EQ(o.jumps_per_day(0.05), 14);
  o.migration_speed_um_per_h = 25.0;  // exactly 6 sites a day
  EXPECT_EQ(o.jumps_per_day(0.1), 6);
}

TEST(AbmOptions, ValidationNamesTheKey) {
  AbmOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.osteoblast_apoptosis = 1.5;
  EXPECT_EQ(o.validate().key, "osteoblast_apoptosis");
  EXPECT_EQ(o.validate().value, "1.5");
  o.msc_apoptosis = 2;  // the first rule broken is reported
  EXPECT_EQ(o.validate().key, "msc_apoptosis");
  o = AbmOptions{};
  o.migration_speed_um_per_h = -1;
  EXPECT_EQ(o.validate().key, "migration_speed_um_per_h");
}

TEST(CellSources, ValidationNamesTheKey) {
  CellSources c;
  EXPECT_TRUE(c.validate().ok());
  c.seed_layer_spacing = 0;
  EXPECT_EQ(c.validate().key, "seed_layer_spacing");
  c = CellSources{};
  c.marrow_seed_depth_mm = -1;
  EXPECT_EQ(c.validate().key, "marrow_seed_depth_mm");
}

}  // namespace
}  // namespace fgs::abm
