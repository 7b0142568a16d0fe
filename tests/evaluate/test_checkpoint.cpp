#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "evaluate/checkpoint.hpp"

using fgs::evaluate::RegenerationState;

namespace {
RegenerationState sample_state() {
  RegenerationState s;
  s.day = 12;
  s.cells = {0, 1, 2, 3, 4, 5, 9, 9};
  fgs::defect::ElementProperties p;
  p.grid = fgs::core::Grid3{2, 1, 1, 1.0, {0, 0, 0}};
  p.youngs_MPa = {0.2f, 104000.0f};
  p.poisson = {0.167f, 0.3f};
  p.permeability_mm4_per_Ns = {0.01f, 0.0f};
  p.porosity = {0.8f, 0.0f};
  p.biot_alpha = {1.0f, 0.0f};
  p.storage_per_MPa = {4e-4f, 0.0f};
  p.filled_fraction = {1.0f, 1.0f};
  s.history = {p, p};
  s.stimulus = {0.5f, 3.5f};
  s.previous_stimulus = {0.25f, 3.0f};
  s.stimulus_day = 12;
  s.previous_stimulus_day = 9;
  s.next_fe_day = 17;
  s.last_displacement_mm = {1e-3, -2e-3, 0.0};
  s.last_pressure_MPa = {0.25, -1e-3};
  s.have_last = true;
  s.run.evaluation.ingrowth_percent = {0.0, 0.5, 1.25};
  s.run.evaluation.immature_percent = {0.0, 0.0, 0.1};
  s.run.evaluation.peak_von_mises_MPa = 123.5;
  s.run.days.resize(3);
  s.run.days[2].day = 2;
  s.run.days[2].cells[1] = 77;
  s.run.days[2].pore_band_fractions[1] = 0.25;
  s.run.days[2].band_error = 0.0625;
  s.run.snapshots.push_back({0, fgs::evaluate::SectionPlane::kYZ, 1.75, 2, 1, {3, 4}});
  s.run.fe_solves = 4;
  s.run.seeded.marrow_cells = 123;
  s.run.seeded.end_face_cells = 7;
  s.run.regional.bins = {{fgs::evaluate::RegionKind::kEnd, 0, 0.0, 1.0, 40}, {fgs::evaluate::RegionKind::kRing, 0, 0.0, 0.75, 40}};
  s.run.regional.front_threshold = 0.4;
  s.run.regional.mature = {0, 0, 1, 2, 30, 7};  // days 0..2
  return s;
}
}  // namespace

TEST(Checkpoint, RoundTripsTheWholeState) {
  const RegenerationState s = sample_state();
  const auto back = fgs::evaluate::decode_checkpoint(fgs::evaluate::encode_checkpoint(s, "k1"), "k1");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->day, 12);
  EXPECT_EQ(back->cells, s.cells);
  ASSERT_EQ(back->history.size(), 2u);
  EXPECT_EQ(back->history[1].youngs_MPa, s.history[1].youngs_MPa);
  EXPECT_EQ(back->history[1].grid.nx, 2);
  EXPECT_EQ(back->stimulus, s.stimulus);
  EXPECT_EQ(back->previous_stimulus, s.previous_stimulus);
  EXPECT_EQ(back->stimulus_day, 12);
  EXPECT_EQ(back->previous_stimulus_day, 9);
  EXPECT_EQ(back->next_fe_day, 17);
  EXPECT_EQ(back->last_displacement_mm, s.last_displacement_mm);
  EXPECT_EQ(back->last_pressure_MPa, s.last_pressure_MPa);
  EXPECT_TRUE(back->have_last);
  EXPECT_EQ(back->run.evaluation.ingrowth_percent, s.run.evaluation.ingrowth_percent);
  EXPECT_EQ(back->run.evaluation.peak_von_mises_MPa, 123.5);
  EXPECT_EQ(back->run.days[2].cells[1], 77u);
  EXPECT_EQ(back->run.days[2].pore_band_fractions[1], 0.25);
  EXPECT_EQ(back->run.days[2].band_error, 0.0625);
  ASSERT_EQ(back->run.snapshots.size(), 1u);
  EXPECT_EQ(back->run.snapshots[0].codes, (std::vector<std::uint8_t>{3, 4}));
  EXPECT_EQ(back->run.snapshots[0].plane, fgs::evaluate::SectionPlane::kYZ);
  EXPECT_EQ(back->run.snapshots[0].offset_mm, 1.75);
  ASSERT_EQ(back->run.regional.bins.size(), 2u);
  EXPECT_EQ(back->run.regional.bins[1].kind, fgs::evaluate::RegionKind::kRing);
  EXPECT_EQ(back->run.regional.bins[1].hi_mm, 0.75);
  EXPECT_EQ(back->run.regional.bins[1].pore_sites, 40u);
  EXPECT_EQ(back->run.regional.front_threshold, 0.4);
  EXPECT_EQ(back->run.regional.mature, s.run.regional.mature);
  EXPECT_EQ(back->run.fe_solves, 4);
  EXPECT_EQ(back->run.seeded.marrow_cells, 123u);
  EXPECT_EQ(back->run.seeded.end_face_cells, 7u);
}

TEST(Checkpoint, OtherRunOrTruncatedFileIsIgnored) {
  const std::string bytes = fgs::evaluate::encode_checkpoint(sample_state(), "k1");
  EXPECT_FALSE(fgs::evaluate::decode_checkpoint(bytes, "k2"));
  for (std::size_t cut : {std::size_t(0), std::size_t(5), bytes.size() / 2, bytes.size() - 1})
    EXPECT_FALSE(fgs::evaluate::decode_checkpoint(bytes.substr(0, cut), "k1")) << cut;
  EXPECT_FALSE(fgs::evaluate::decode_checkpoint(bytes + "x", "k1"));
  RegenerationState overdue = sample_state();
  overdue.next_fe_day = overdue.stimulus_day;  // an update due on a day already solved: not this loop's
  EXPECT_FALSE(fgs::evaluate::decode_checkpoint(fgs::evaluate::encode_checkpoint(overdue, "k1"), "k1"));
}

TEST(Checkpoint, StableHashIsFnv1a) {
  EXPECT_EQ(fgs::evaluate::stable_hash(""), "cbf29ce484222325");
  EXPECT_EQ(fgs::evaluate::stable_hash("a"), "af63dc4c8601ec8c");
}

// Writes the seed corpus of the checkpoint fuzz target (tests/fuzz/corpus/checkpoint, key "fuzz"):
//   FGS_WRITE_FUZZ_SEEDS=tests/fuzz/corpus/checkpoint build/tests/evaluate/test_evaluate
//       --gtest_also_run_disabled_tests --gtest_filter=Checkpoint.DISABLED_WriteFuzzSeeds
TEST(Checkpoint, DISABLED_WriteFuzzSeeds) {
  const char* dir = std::getenv("FGS_WRITE_FUZZ_SEEDS");
  ASSERT_NE(dir, nullptr);
  RegenerationState full = sample_state();
  RegenerationState empty;
  RegenerationState early = sample_state();
  early.history.resize(1);
  early.stimulus.clear();
  early.previous_stimulus.clear();
  early.stimulus_day = early.previous_stimulus_day = 0;
  early.next_fe_day = 6;
  early.have_last = false;
  early.run.snapshots.clear();
  const std::pair<const char*, const RegenerationState*> seeds[] = {
      {"full.bin", &full}, {"empty.bin", &empty}, {"early.bin", &early}};
  for (const auto& [name, state] : seeds) {
    std::ofstream out(std::string(dir) + "/" + name, std::ios::binary);
    const std::string bytes = fgs::evaluate::encode_checkpoint(*state, "fuzz");
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
}
