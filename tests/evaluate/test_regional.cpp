// Regional ingrowth (evaluate/regional.hpp): the bins on a hand-made model whose counts are known,
// the front depth definition, and the partition of the pore sites and the global ingrowth on the tiny
// coupled case.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "abm/regeneration_model.hpp"
#include "abm/rules.hpp"
#include "core/error.hpp"
#include "evaluate/regional.hpp"
#include "tiny_case.hpp"

namespace {

using namespace fgs;
using evaluate::RegionBin;
using evaluate::RegionKind;
constexpr auto kPore = std::uint8_t(core::Label::kPore);
constexpr auto kMature = std::uint8_t(abm::Tissue::kMatureBone);

// 8 x 8 x 24 sites of 0.5 mm, axis at x = y = 0; bone below layer 4 and from layer 20 (end faces at
// z = 2 and 10 mm); the scaffold box is layers 4..19, all pore but the column i = j = 0 (a strut at
// r = 2.47 mm).
defect::DefectModel hand_made_model() {
  defect::DefectModel m;
  m.lattice = core::Grid3{8, 8, 24, 0.5, {-2.0, -2.0, 0.0}};
  m.labels.assign(m.lattice.size(), std::uint8_t(core::Label::kCortical));
  m.defect_k0 = 4;
  m.defect_k1 = 20;
  m.scaffold_box.lo = {0, 0, 4};
  m.scaffold_box.hi = {8, 8, 20};
  m.scaffold_origin_mm = {0.0, 0.0, 2.0};
  for (int k = 4; k < 20; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        m.labels[m.lattice.index(i, j, k)] = i == 0 && j == 0 ? std::uint8_t(core::Label::kScaffold) : kPore;
  return m;
}

// Mature bone (tissue) on whole layers 4, 5, 6, 10, 11 and 19, on the y > 0 half of layer 7, and on
// the strut column and the bone (which must not count).
std::vector<std::uint8_t> hand_made_tissue(const defect::DefectModel& m) {
  std::vector<std::uint8_t> t(m.lattice.size(), 0);
  for (int k = 0; k < m.lattice.nz; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const bool layer = k == 4 || k == 5 || k == 6 || k == 10 || k == 11 || k == 19 || (k == 7 && j >= 4);
        if (layer || (i == 0 && j == 0) || k < 4) t[m.lattice.index(i, j, k)] = kMature;
      }
  return t;
}

std::vector<std::size_t> of_kind(const std::vector<RegionBin>& bins, RegionKind kind) {
  std::vector<std::size_t> out;
  for (std::size_t b = 0; b < bins.size(); ++b)
    if (bins[b].kind == kind) out.push_back(b);
  return out;
}

}  // namespace

TEST(Regional, HandMadeModelHasTheBinsAndCountsWorkedOutByHand) {
  const defect::DefectModel m = hand_made_model();
  evaluate::RegionalOptions o;
  o.end_bin_mm = 1.0;
  o.ring_mm = 1.0;
  // 2 mm cells from the bottom of the scaffold: rows are scaffold z in [0, 2), [2, 4), ...
  const evaluate::RegionalLayout layout(m, [](double, double z) { return z / 2.0; }, o);
  const auto& bins = layout.bins();
  EXPECT_EQ(layout.pore_sites(), 16u * 63u);
  // Layers 4..11 are nearer the distal face (centres 0.25 .. 3.75 mm from it), 12..19 the proximal one.
  const auto end = of_kind(bins, RegionKind::kEnd), distal = of_kind(bins, RegionKind::kDistal),
             proximal = of_kind(bins, RegionKind::kProximal), row = of_kind(bins, RegionKind::kRow),
             ring = of_kind(bins, RegionKind::kRing);
  ASSERT_EQ(end.size(), 4u);
  ASSERT_EQ(distal.size(), 4u);
  ASSERT_EQ(proximal.size(), 4u);
  ASSERT_EQ(row.size(), 4u);
  ASSERT_EQ(ring.size(), 3u);
  for (int b = 0; b < 4; ++b) {
    EXPECT_EQ(bins[distal[b]].pore_sites, 126u) << b;  // two layers of 63
    EXPECT_EQ(bins[proximal[b]].pore_sites, 126u) << b;
    EXPECT_EQ(bins[end[b]].pore_sites, 252u) << b;
    EXPECT_EQ(bins[row[b]].pore_sites, 252u) << b;     // four layers
    EXPECT_DOUBLE_EQ(bins[end[b]].lo_mm, b) << b;
    EXPECT_DOUBLE_EQ(bins[end[b]].hi_mm, b + 1.0) << b;
    EXPECT_DOUBLE_EQ(bins[row[b]].lo_mm, 2.0 * b) << b;  // from the distal face
    EXPECT_DOUBLE_EQ(bins[row[b]].hi_mm, 2.0 * b + 2.0) << b;
  }
  // Column centres at |x|, |y| in {0.25, 0.75, 1.25, 1.75}: 12 within 1 mm, 40 in [1, 2), 12 beyond,
  // one of which is the strut column.
  EXPECT_EQ(bins[ring[0]].pore_sites, 12u * 16u);
  EXPECT_EQ(bins[ring[1]].pore_sites, 40u * 16u);
  EXPECT_EQ(bins[ring[2]].pore_sites, 11u * 16u);

  const auto mature = layout.mature_sites(hand_made_tissue(m));
  ASSERT_EQ(mature.size(), bins.size());
  const std::vector<std::uint64_t> distal_m{126, 63 + 32, 0, 126}, proximal_m{63, 0, 0, 0};
  for (int b = 0; b < 4; ++b) {
    EXPECT_EQ(mature[distal[b]], distal_m[b]) << b;
    EXPECT_EQ(mature[proximal[b]], proximal_m[b]) << b;
    EXPECT_EQ(mature[end[b]], distal_m[b] + proximal_m[b]) << b;
  }
  EXPECT_EQ(mature[row[0]], 3u * 63u + 32u);
  EXPECT_EQ(mature[row[1]], 126u);
  EXPECT_EQ(mature[row[2]], 0u);
  EXPECT_EQ(mature[row[3]], 63u);
  EXPECT_EQ(mature[ring[0]], 12u * 6u + 6u);  // six whole layers and the y > 0 half of layer 7
  EXPECT_EQ(mature[ring[1]], 40u * 6u + 20u);
  EXPECT_EQ(mature[ring[2]], 11u * 6u + 6u);

  // Front: distal bins 100 %, 75 %, 0 %, 100 %: the farthest at 50 % or more ends at 4 mm (the gap
  // does not stop it); proximal bin 0 is exactly 50 % (>= the threshold), the others 0 %: 1 mm.
  auto series = layout.series();
  layout.record(hand_made_tissue(m), series);
  ASSERT_EQ(series.days(), 1u);
  EXPECT_DOUBLE_EQ(series.front_depth_mm(0, RegionKind::kDistal), 4.0);
  EXPECT_DOUBLE_EQ(series.front_depth_mm(0, RegionKind::kProximal), 1.0);
  EXPECT_DOUBLE_EQ(series.ingrowth_percent(0, distal[1]), 100.0 * 95.0 / 126.0);
}

TEST(Regional, FrontDepthIsTheFarEdgeOfTheFarthestBinAtTheThreshold) {
  auto bin = [](int i, std::uint64_t pores) { return RegionBin{RegionKind::kDistal, i, double(i), i + 1.0, pores}; };
  const std::vector<RegionBin> bins{bin(0, 10), bin(1, 10), bin(2, 10), bin(3, 0), bin(4, 10)};
  using M = std::vector<std::uint64_t>;
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{6, 5, 9, 0, 4}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{4, 6, 4, 0, 3}, 0.5), 2.0);   // a slow first bin
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{4, 4, 4, 0, 5}, 0.5), 5.0);   // exactly 50 % counts
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{4, 4, 4, 0, 4}, 0.5), 0.0);   // none
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{10, 10, 9, 0, 0}, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(evaluate::front_depth_mm(bins, M{10, 10, 10, 0, 10}, 1.0), 5.0);  // empty bin 3 skipped
  EXPECT_THROW(evaluate::front_depth_mm(bins, M{1, 2}, 0.5), std::invalid_argument);
}

TEST(Regional, EveryKindPartitionsThePoreSitesAndAveragesToTheGlobalIngrowth) {
  const auto& c = test::tiny_case();
  ASSERT_TRUE(c.feasible) << c.infeasible_reason;
  abm::AbmOptions ao;
  ao.seed = 5;
  abm::RegenerationModel cells(c.model.lattice, c.model.labels, 10, ao);
  cells.seed_initial_cells();
  // Mature osteoblasts on every 3rd pore site and every 7th callus site (not pores: they must not count).
  const auto& labels = c.model.labels;
  for (std::size_t s = 0; s < labels.size(); ++s)
    if ((labels[s] == kPore && s % 3 == 0) || (labels[s] == std::uint8_t(core::Label::kCallus) && s % 7 == 0))
      cells.place_cell(s, abm::Cell::kMatureOsteoblast, 10);
  const evaluate::RegionalLayout layout(c.model, evaluate::axial_phase_of(c.closure.solved));
  const std::vector<float> mature_band(cells.element_grid().size(), 0.3f);
  for (int day = 0; day < 3; ++day) {
    if (day > 0) cells.step(20 + day, mature_band);  // past the initial granulation: cells act
    const abm::Metrics metrics = cells.metrics();
    ASSERT_GT(metrics.ingrowth, 0.2);
    const auto mature = layout.mature_sites(cells.tissue());
    const auto& bins = layout.bins();
    EXPECT_EQ(layout.pore_sites(), metrics.pore_sites);
    for (auto kind : {RegionKind::kEnd, RegionKind::kRow, RegionKind::kRing}) {
      std::uint64_t pores = 0, bone = 0;
      double weighted = 0;
      std::size_t n = 0;
      for (std::size_t b = 0; b < bins.size(); ++b) {
        if (bins[b].kind != kind) continue;
        ++n;
        pores += bins[b].pore_sites;
        bone += mature[b];
        if (bins[b].pore_sites > 0) weighted += double(bins[b].pore_sites) * double(mature[b]) / double(bins[b].pore_sites);
      }
      EXPECT_GT(n, 1u) << evaluate::to_string(kind);
      EXPECT_EQ(pores, metrics.pore_sites) << evaluate::to_string(kind);
      EXPECT_NEAR(weighted / double(pores), metrics.ingrowth, 1e-12) << evaluate::to_string(kind);
      EXPECT_EQ(double(bone), std::round(metrics.ingrowth * double(metrics.pore_sites))) << evaluate::to_string(kind);
    }
    // The two sides together are the nearest-end bins.
    for (std::size_t b = 0; b < bins.size(); ++b) {
      if (bins[b].kind != RegionKind::kEnd) continue;
      std::uint64_t sides = 0, side_pores = 0;
      for (std::size_t q = 0; q < bins.size(); ++q)
        if ((bins[q].kind == RegionKind::kDistal || bins[q].kind == RegionKind::kProximal) &&
            bins[q].index == bins[b].index)
          sides += mature[q], side_pores += bins[q].pore_sites;
      EXPECT_EQ(sides, mature[b]);
      EXPECT_EQ(side_pores, bins[b].pore_sites);
    }
  }
  // 6 mm scaffold of 2 mm cells centred on its mid-height: rows [-3, -2), ... in cells of 2 mm
  // -> u_z in [-1.5, 1.5): rows -2 .. 1, four of them; 3 end bins; 5 mm radius in 0.75 mm rings: 7.
  EXPECT_EQ(of_kind(layout.bins(), RegionKind::kRow).size(), 4u);
  EXPECT_EQ(of_kind(layout.bins(), RegionKind::kEnd).size(), 3u);
  EXPECT_EQ(of_kind(layout.bins(), RegionKind::kRing).size(), 7u);
}

TEST(Regional, OptionsAreValidatedByName) {
  const defect::DefectModel m = hand_made_model();
  evaluate::RegionalOptions o;
  o.front_threshold = 0;
  try {
    evaluate::RegionalLayout layout(m, {}, o);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("front_threshold"), std::string::npos) << e.what();
  }
}
