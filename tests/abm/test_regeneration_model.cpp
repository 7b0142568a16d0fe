#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "abm/regeneration_model.hpp"
#include "abm_test_util.hpp"
#include "core/error.hpp"

namespace fgs::abm {
namespace {

using core::Grid3;
using core::Label;
using testing::L;

// Tests run single-threaded unless they compare thread counts themselves (they set 1 and 2 and
// restore), so a busy machine's scheduling does not stretch the other tests.
class SingleThreadEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { omp_set_num_threads(1); }
};
[[maybe_unused]] const auto* const kSingleThread =
    ::testing::AddGlobalTestEnvironment(new SingleThreadEnvironment);

// Rules off except the ones a test switches on.
AbmOptions only(bool migration, bool proliferation, bool differentiation, bool apoptosis) {
  AbmOptions o;
  o.enable_migration = migration;
  o.enable_proliferation = proliferation;
  o.enable_differentiation = differentiation;
  o.enable_apoptosis = apoptosis;
  return o;
}

std::size_t count(const RegenerationModel& m, Cell c) {
  return std::size_t(std::count(m.cells().begin(), m.cells().end(), std::uint8_t(c)));
}
std::size_t total_cells(const RegenerationModel& m) {
  return m.cells().size() - count(m, Cell::kNone);
}

TEST(RegenerationModel, RejectsBadShapes) {
  Grid3 g{10, 10, 10, 0.1};
  EXPECT_THROW(RegenerationModel(g, std::vector<std::uint8_t>(999, 1), 5), std::invalid_argument);
  EXPECT_THROW(RegenerationModel(g, testing::uniform_box(g, Label::kPore), 3), std::invalid_argument);
  RegenerationModel m(g, testing::uniform_box(g, Label::kPore), 5);
  std::vector<float> wrong(7, 0.2f);
  EXPECT_THROW(m.step(1, wrong), std::invalid_argument);
  auto lab = testing::uniform_box(g, Label::kPore);
  lab[0] = L(Label::kScaffold);
  RegenerationModel solid(g, lab, 5);
  EXPECT_THROW(solid.place_cell(0, Cell::kMsc), std::invalid_argument);
  AbmOptions bad;
  bad.msc_proliferation = -0.1;
  EXPECT_THROW(RegenerationModel(g, testing::uniform_box(g, Label::kPore), 5, bad), core::InputError);
}

TEST(RegenerationModel, CellsAreConservedWithoutProliferationAndApoptosis) {
  // A pore box with solid pillars, closed by a cortical shell (exits impossible).
  Grid3 g{30, 30, 30, 0.1};
  std::vector<std::uint8_t> lab(g.size(), L(Label::kPore));
  for (int k = 0; k < 30; ++k)
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 30; ++i) {
        const bool shell = i == 0 || j == 0 || k == 0 || i == 29 || j == 29 || k == 29;
        const bool pillar = (i % 6 < 2) && (j % 6 < 2);
        if (shell) lab[g.index(i, j, k)] = L(Label::kCortical);
        else if (pillar) lab[g.index(i, j, k)] = L(Label::kScaffold);
      }
  for (bool guided : {false, true}) {
    AbmOptions o = only(true, false, true, false);
    o.surface_guided_migration = guided;
    RegenerationModel m(g, lab, 5, o);
    std::size_t placed = 0;
    for (std::size_t s = 0; s < g.size(); s += 7)
      if (lab[s] == L(Label::kPore)) {
        m.place_cell(s, Cell::kMsc, 10);
        ++placed;
      }
    std::vector<float> stim(m.element_grid().size());
    for (std::size_t e = 0; e < stim.size(); ++e) stim[e] = (e % 2) ? 0.2f : 2.0f;
    for (int day = 1; day <= 12; ++day) {
      m.step(day, stim);
      ASSERT_EQ(total_cells(m), placed) << "day " << day;
    }
    EXPECT_GT(count(m, Cell::kMatureOsteoblast), 0u);  // differentiation changes types only
    EXPECT_GT(count(m, Cell::kChondrocyte), 0u);
    for (std::size_t s = 0; s < g.size(); ++s) {
      if (m.cells()[s] != 0) {
        ASSERT_EQ(lab[s], L(Label::kPore)) << "cell on a solid site";
      }
    }
  }
}

TEST(RegenerationModel, FreeMigrationMeanSquaredDisplacementIsTheRandomWalkValue) {
  // 125 MSCs far apart in an open box; each carries a distinct age, which moves with it, so it can
  // be followed. Expected <r^2> = jumps x h^2 per day.
  const int n = 72;
  Grid3 g{n, n, n, 0.1};
  const int days = 4;
  double sum_r2 = 0, sum_dx = 0, sum_dy = 0, sum_dz = 0;
  int tracked = 0;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    AbmOptions o = only(true, false, false, false);
    o.surface_guided_migration = false;
    o.remove_cells_leaving_tissue = false;
    o.seed = seed;
    RegenerationModel m(g, testing::uniform_box(g, Label::kCallus), 4, o);
    ASSERT_EQ(m.jumps_per_day(), 7);
    std::map<int, std::array<int, 3>> start;
    int id = 0;
    for (int a = 12; a <= 60; a += 12)
      for (int b = 12; b <= 60; b += 12)
        for (int c = 12; c <= 60; c += 12) {
          m.place_cell(g.index(a, b, c), Cell::kMsc, id);
          start[id++] = {a, b, c};
        }
    for (int day = 1; day <= days; ++day) m.step(day, {});
    ASSERT_EQ(total_cells(m), 125u);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const std::size_t s = g.index(i, j, k);
          if (!m.cells()[s]) continue;
          const auto it = start.find(int(m.ages()[s]) - days);
          ASSERT_NE(it, start.end());
          const double dx = i - it->second[0], dy = j - it->second[1], dz = k - it->second[2];
          sum_r2 += dx * dx + dy * dy + dz * dz;
          sum_dx += dx;
          sum_dy += dy;
          sum_dz += dz;
          ++tracked;
        }
  }
  ASSERT_EQ(tracked, 500);
  const double expected = 7.0 * days;  // in h^2
  const double msd = sum_r2 / tracked;
  // sd of the mean ~ 0.82 x expected / sqrt(500) = 3.7 %: allow 4 sd.
  EXPECT_NEAR(msd, expected, 0.15 * expected) << "MSD " << msd << " h^2";
  // No drift: per-axis sd of the mean ~ sqrt(28/3 / 500) = 0.14 sites.
  EXPECT_NEAR(sum_dx / tracked, 0.0, 0.6);
  EXPECT_NEAR(sum_dy / tracked, 0.0, 0.6);
  EXPECT_NEAR(sum_dz / tracked, 0.0, 0.6);
}

TEST(RegenerationModel, DifferentiationFollowsEachElementsStimulusBand) {
  // Five elements along x, each packed with old MSCs; no surfaces needed.
  Grid3 g{20, 4, 4, 0.1};
  AbmOptions o = only(false, false, true, false);
  o.differentiation_on_surfaces_only = false;
  RegenerationModel m(g, testing::uniform_box(g, Label::kPore), 4, o);
  for (std::size_t s = 0; s < g.size(); ++s) m.place_cell(s, Cell::kMsc, 10);
  const std::vector<float> stim = {0.005f, 0.3f, 0.8f, 2.0f, 5.0f};
  const Cell expected[5] = {Cell::kNone, Cell::kMatureOsteoblast, Cell::kImmatureOsteoblast,
                            Cell::kChondrocyte, Cell::kFibroblast};
  m.step(5, stim);  // initial granulation days: nothing differentiates
  EXPECT_EQ(count(m, Cell::kMsc), g.size());
  m.step(6, stim);
  for (int e = 0; e < 5; ++e) {
    std::map<Cell, int> c;
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 4 * e; i < 4 * e + 4; ++i) ++c[Cell(m.cells()[g.index(i, j, k)])];
    const int n = e == 0 ? 0 : 19;  // floor(0.3 x 64)
    EXPECT_EQ(c[Cell::kMsc], 64 - n) << "element " << e;
    if (e > 0) {
      EXPECT_EQ(c[expected[e]], n) << "element " << e;
    }
  }
  // Young MSCs do not differentiate.
  RegenerationModel young(g, testing::uniform_box(g, Label::kPore), 4, o);
  for (std::size_t s = 0; s < g.size(); ++s) young.place_cell(s, Cell::kMsc, 2);
  young.step(6, stim);
  EXPECT_EQ(count(young, Cell::kMsc), g.size());
}

TEST(RegenerationModel, DifferentiationOnSurfacesOnlyNeedsASurface) {
  Grid3 g{8, 8, 8, 0.1};
  std::vector<std::uint8_t> lab(g.size(), L(Label::kPore));
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) lab[g.index(i, j, 0)] = L(Label::kScaffold);
  AbmOptions o = only(false, false, true, false);
  RegenerationModel m(g, lab, 8, o);
  for (int k = 1; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) m.place_cell(g.index(i, j, k), Cell::kMsc, 10);
  const std::vector<float> stim = {0.2f};
  m.step(6, stim);
  // floor(0.3 x 64 eligible in the layer on the scaffold) = 19, all in layer k = 1.
  EXPECT_EQ(count(m, Cell::kMatureOsteoblast), 19u);
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (m.cells()[s] == std::uint8_t(Cell::kMatureOsteoblast)) {
      EXPECT_EQ(s / 64, 1u);
    }
  }
}

TEST(RegenerationModel, ProliferationOnlyIntoFreeNeighbours) {
  Grid3 g{8, 8, 8, 0.1};
  const auto box = testing::uniform_box(g, Label::kPore);
  // Packed: no free neighbour, no division.
  {
    RegenerationModel m(g, box, 8, only(false, true, false, false));
    for (std::size_t s = 0; s < g.size(); ++s) m.place_cell(s, Cell::kMsc);
    m.step(1, {});
    EXPECT_EQ(count(m, Cell::kMsc), g.size());
  }
  // Lower half packed: only the top layer can divide, and only into the layer above it.
  {
    RegenerationModel m(g, box, 8, only(false, true, false, false));
    for (std::size_t s = 0; s < g.size() / 2; ++s) m.place_cell(s, Cell::kMsc);
    m.step(1, {});
    const std::size_t n = count(m, Cell::kMsc);
    EXPECT_GT(n, 256u);
    EXPECT_LE(n, 256u + 64u);
    for (std::size_t s = 5 * 64; s < g.size(); ++s) EXPECT_EQ(m.cells()[s], 0) << s;
  }
  // Differentiated cells divide only where the stimulus favours them.
  for (float s : {0.2f, 5.0f}) {
    RegenerationModel m(g, box, 8, only(false, true, false, false));
    for (std::size_t q = 0; q < 128; ++q) m.place_cell(q, Cell::kFibroblast);
    const std::vector<float> stim = {s};
    m.step(1, stim);
    const std::size_t n = count(m, Cell::kFibroblast);
    if (s < 1) {
      EXPECT_EQ(n, 128u);
    } else {
      EXPECT_GT(n, 128u);
      EXPECT_LE(n, 128u + 64u);
    }
  }
  // An element with a single MSC never divides under floor rounding (floor(0.6) = 0).
  {
    RegenerationModel m(g, box, 8, only(false, true, false, false));
    m.place_cell(g.index(4, 4, 4), Cell::kMsc);
    for (int day = 1; day <= 5; ++day) m.step(day, {});
    EXPECT_EQ(count(m, Cell::kMsc), 1u);
  }
}

struct ApoptosisCase {
  Cell cell;
  float stimulus;
  bool osteoblast_rule;
  std::size_t survivors;  // of 100
};

TEST(RegenerationModel, ApoptosisRates) {
  Grid3 g{10, 10, 10, 0.1};
  const auto box = testing::uniform_box(g, Label::kPore);
  const ApoptosisCase cases[] = {
      {Cell::kMsc, 0.2f, false, 95},                // MSCs always, 0.05
      {Cell::kFibroblast, 0.2f, false, 95},         // not favoured, 0.05
      {Cell::kFibroblast, 5.0f, false, 100},        // favoured
      {Cell::kChondrocyte, 0.005f, false, 90},      // resorption, 0.1
      {Cell::kChondrocyte, 2.0f, false, 100},       // favoured
      {Cell::kMatureOsteoblast, 0.005f, false, 84}, // resorption, 0.16
      {Cell::kMatureOsteoblast, 2.0f, false, 100},  // later version: only under resorption
      {Cell::kMatureOsteoblast, 2.0f, true, 84},    // earlier version
      {Cell::kImmatureOsteoblast, 0.2f, true, 84},
      {Cell::kImmatureOsteoblast, 0.8f, true, 100},
  };
  for (const auto& c : cases) {
    AbmOptions o = only(false, false, false, true);
    o.osteoblast_apoptosis_outside_bone_stimulus = c.osteoblast_rule;
    RegenerationModel m(g, box, 10, o);
    for (std::size_t s = 0; s < 1000; s += 10) m.place_cell(s, c.cell, 10);
    const std::vector<float> stim = {c.stimulus};
    m.step(3, stim);  // initial days: no apoptosis
    EXPECT_EQ(count(m, c.cell), 100u);
    m.step(6, stim);
    EXPECT_EQ(count(m, c.cell), c.survivors) << to_string(c.cell) << " at S = " << c.stimulus;
  }
  // Stochastic rounding keeps the mean rate on small counts: 10 osteoblasts, 0.16/day.
  double died = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    AbmOptions o = only(false, false, false, true);
    o.rounding = EventRounding::kStochastic;
    o.seed = std::uint64_t(t + 1);
    RegenerationModel m(g, box, 10, o);
    for (std::size_t s = 0; s < 100; s += 10) m.place_cell(s, Cell::kMatureOsteoblast);
    const std::vector<float> stim = {0.001f};
    m.step(6, stim);
    died += 10.0 - double(count(m, Cell::kMatureOsteoblast));
  }
  // mean 1.6, sd of the mean sqrt(0.24 / 300) = 0.028.
  EXPECT_NEAR(died / trials, 1.6, 0.12);
}

Grid3 defect_grid() { return Grid3{40, 40, 100, 0.1}; }
std::vector<std::uint8_t> defect_labels() {
  return testing::defect_lattice(defect_grid(), 20, 12.0, 18.0, 20.0, 10, 3);
}

TEST(RegenerationModel, SeedingFindsBoneEndsMarrowAndPeriosteum) {
  const Grid3 g = defect_grid();
  const auto lab = defect_labels();
  RegenerationModel m(g, lab, 4);
  const SeedSummary sum = m.seed_initial_cells();
  ASSERT_EQ(sum.ends.size(), 2u);
  EXPECT_EQ(sum.ends[0].layer, 19);
  EXPECT_EQ(sum.ends[0].direction, -1);
  EXPECT_EQ(sum.ends[1].layer, 80);
  EXPECT_EQ(sum.ends[1].direction, +1);
  EXPECT_GT(sum.marrow_cells, 0u);
  EXPECT_GT(sum.periosteal_cells, 0u);
  std::size_t marrow = 0, perio = 0;
  for (int k = 0; k < g.nz; ++k) {
    const int o = k < 50 ? 19 - k : k - 80;  // layers from the bone end into the bone
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t s = g.index(i, j, k);
        const bool msc = m.cells()[s] == std::uint8_t(Cell::kMsc);
        if (lab[s] == L(Label::kMarrow)) {
          // Every marrow site on every 3rd layer over 2 mm (20 layers) from the end; none elsewhere.
          EXPECT_EQ(msc, o >= 0 && o < 20 && o % 3 == 0) << i << "," << j << "," << k;
          marrow += msc;
        } else if (lab[s] == L(Label::kCallus)) {
          const double r = std::hypot(i + 0.5 - 20, j + 0.5 - 20);
          const bool on_bone = o >= 0 && r < 19.0;  // the first callus ring touches the cortex
          if (msc) {
            EXPECT_TRUE(on_bone && o % 3 == 0) << i << "," << j << "," << k;
            ++perio;
          }
        } else {
          EXPECT_FALSE(msc);
        }
      }
  }
  EXPECT_EQ(marrow, sum.marrow_cells);
  EXPECT_EQ(perio, sum.periosteal_cells);
  EXPECT_EQ(total_cells(m), marrow + perio);
}

TEST(RegenerationModel, CorticalEndFaceSeedingFillsTheLayerInFrontOfEachCut) {
  const Grid3 g = defect_grid();
  const auto lab = defect_labels();
  CellSources only_faces;
  only_faces.seed_marrow = false;
  only_faces.seed_periosteum = false;
  only_faces.seed_cortical_end_faces = true;
  RegenerationModel m(g, lab, 4, AbmOptions{}, only_faces);
  const SeedSummary sum = m.seed_initial_cells();
  EXPECT_EQ(sum.marrow_cells + sum.periosteal_cells, 0u);
  // Bone ends at layers 19 (distal) and 80 (proximal): the gap-side layers 20 and 79, every cell-space
  // site there whose bone-side neighbour is cortical, and nothing else.
  std::size_t expected = 0;
  for (int k : {20, 79})
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t s = g.index(i, j, k);
        const std::size_t bone_side = g.index(i, j, k == 20 ? 19 : 80);
        const bool in_front = lab[bone_side] == L(Label::kCortical) &&
                              (lab[s] == L(Label::kPore) || lab[s] == L(Label::kCallus));
        EXPECT_EQ(m.cells()[s] == std::uint8_t(Cell::kMsc), in_front) << i << "," << j << "," << k;
        expected += in_front;
      }
  EXPECT_GT(expected, 0u);
  EXPECT_EQ(sum.end_face_cells, expected);
  EXPECT_EQ(total_cells(m), expected);
  // Off by default.
  RegenerationModel d(g, lab, 4);
  EXPECT_EQ(d.seed_initial_cells().end_face_cells, 0u);
}

TEST(RegenerationModel, MarrowCellsThatOnlyMigrateNeitherDivideNorDifferentiate) {
  const Grid3 g = defect_grid();
  const auto lab = defect_labels();
  CellSources marrow_only;
  marrow_only.seed_periosteum = false;
  // No migration, so every cell stays on the marrow site it was seeded on; a mature-bone stimulus
  // everywhere, so marrow MSCs would divide and differentiate.
  const AbmOptions o = only(false, true, true, false);
  auto run = [&](bool migrate_only) {
    CellSources c = marrow_only;
    c.marrow_cells_migrate_only = migrate_only;
    RegenerationModel m(g, lab, 4, o, c);
    const std::size_t seeded = m.seed_initial_cells().marrow_cells;
    const std::vector<float> bone(m.element_grid().size(), 0.6f);
    for (int day = 1; day <= 15; ++day) m.step(day, bone);
    return std::pair{seeded, m};
  };
  const auto [seeded, passive] = run(true);
  ASSERT_GT(seeded, 0u);
  EXPECT_EQ(count(passive, Cell::kMsc), seeded);
  EXPECT_EQ(total_cells(passive), seeded);
  const auto [seeded_too, active] = run(false);  // the control: the same marrow cells act
  EXPECT_EQ(seeded_too, seeded);
  EXPECT_GT(total_cells(active), seeded);
  EXPECT_LT(count(active, Cell::kMsc), total_cells(active));
}

TEST(RegenerationModel, BoneEndsIgnoreCutEndsAndPadding) {
  // Void padding above the proximal segment (as the defect model pads to an FE multiple): its cut
  // end is not a bone end. A lattice with bone only on one side has no bone end at all.
  const Grid3 g{40, 40, 120, 0.1};
  auto lab = testing::defect_lattice(Grid3{40, 40, 100, 0.1}, 20, 12.0, 18.0, 20.0, 10, 3);
  lab.resize(g.size(), L(Label::kVoid));
  RegenerationModel m(g, lab, 4);
  const auto ends = m.find_bone_ends();
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(ends[0].layer, 19);
  EXPECT_EQ(ends[1].layer, 80);
  const SeedSummary sum = m.seed_initial_cells();
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (m.cells()[s]) {
      const int k = int(s / (40 * 40));
      ASSERT_TRUE(k <= 19 || (k >= 80 && k < 100)) << k;  // in the bone segments only
    }
  }
  EXPECT_GT(sum.marrow_cells, 0u);
  auto one_side = lab;
  for (std::size_t s = 0; s < std::size_t(40 * 40 * 20); ++s) one_side[s] = L(Label::kCallus);
  RegenerationModel single(g, one_side, 4);
  EXPECT_TRUE(single.find_bone_ends().empty());
}

// A stimulus field mixing every band, varying over elements.
std::vector<float> mixed_stimulus(const RegenerationModel& m) {
  const Grid3& e = m.element_grid();
  std::vector<float> s(e.size());
  const float bands[] = {0.005f, 0.2f, 0.2f, 0.2f, 0.8f, 2.0f, 5.0f};
  for (int k = 0; k < e.nz; ++k)
    for (int j = 0; j < e.ny; ++j)
      for (int i = 0; i < e.nx; ++i) s[e.index(i, j, k)] = bands[(i + 2 * j + 3 * k) % 7];
  return s;
}

std::vector<std::uint8_t> run_defect(std::uint64_t seed, int threads, int days,
                                     std::vector<std::uint8_t>* ages = nullptr) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  AbmOptions o;
  o.seed = seed;
  RegenerationModel m(defect_grid(), defect_labels(), 4, o);
  m.seed_initial_cells();
  const auto stim = mixed_stimulus(m);
  for (int day = 1; day <= days; ++day) m.step(day, day < 6 ? std::span<const float>() : stim);
  omp_set_num_threads(before);
  if (ages) *ages = m.ages();
  return m.cells();
}

TEST(RegenerationModel, SeedDeterministicAndThreadCountIndependent) {
  std::vector<std::uint8_t> a1, a2;
  const auto c1 = run_defect(7, 1, 10, &a1);
  const auto c2 = run_defect(7, 2, 10, &a2);
  EXPECT_TRUE(c1 == c2) << "1 vs 2 threads";
  EXPECT_TRUE(a1 == a2);
  const auto again = run_defect(7, 2, 10);
  EXPECT_TRUE(c2 == again);
  const auto other = run_defect(8, 2, 10);
  EXPECT_FALSE(c2 == other) << "a different seed must give a different state";
}

TEST(RegenerationModel, SyntheticDefectGrowsBoneFromTheBoneEnds) {
  // A 12 mm gap between the bone ends; 25 days.
  const Grid3 g{40, 40, 160, 0.1};
  const auto lab = testing::defect_lattice(g, 20, 12.0, 18.0, 20.0, 10, 3);
  RegenerationModel m(g, lab, 4);
  m.seed_initial_cells();
  std::vector<float> stim(m.element_grid().size(), 0.2f);  // mature bone favoured everywhere
  double last = 0;
  for (int day = 1; day <= 25; ++day) {
    m.step(day, day < 6 ? std::span<const float>() : std::span<const float>(stim));
    const double ing = m.metrics().ingrowth;
    EXPECT_GE(ing + 0.02, last) << "day " << day;  // ingrowth grows (small apoptosis noise allowed)
    last = ing;
  }
  const Metrics met = m.metrics();
  EXPECT_GT(met.ingrowth, 0.005);
  EXPECT_GT(met.cell_counts[std::size_t(Cell::kMatureOsteoblast)], 0u);
  EXPECT_EQ(met.cell_counts[std::size_t(Cell::kFibroblast)], 0u);
  EXPECT_NEAR(std::accumulate(met.scaffold_tissue_fractions.begin(), met.scaffold_tissue_fractions.end(), 0.0),
              1.0, 1e-12);
  // Bone in the pores near the bone ends exceeds bone in the middle of the gap.
  std::size_t ends = 0, middle = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (lab[s] != L(Label::kPore) || m.tissue()[s] != std::uint8_t(Tissue::kMatureBone)) continue;
    const int k = int(s / (std::size_t(g.nx) * g.ny));
    if (k < 40 || k >= 120) ++ends;  // first 2 mm of the gap on each side
    else if (k >= 60 && k < 100) ++middle;  // central 4 mm
  }
  EXPECT_GT(ends, 3 * middle + 10) << "ends " << ends << " middle " << middle;
  // Element tissue fractions agree with the per-site tissue.
  std::vector<float> frac, space;
  m.element_tissue_fractions(frac, &space);
  ASSERT_EQ(frac.size(), m.element_grid().size() * kNumTissueTypes);
  double mature_sites = 0;
  for (std::size_t e = 0; e < space.size(); ++e)
    mature_sites += double(frac[e * kNumTissueTypes + std::size_t(Tissue::kMatureBone)]) * space[e] * 64.0;
  std::size_t direct = 0;
  for (std::size_t s = 0; s < g.size(); ++s)
    direct += m.tissue()[s] == std::uint8_t(Tissue::kMatureBone);
  EXPECT_NEAR(mature_sites, double(direct), 1e-3 * double(direct) + 1);
}

}  // namespace
}  // namespace fgs::abm

namespace fgs::abm {
namespace {

TEST(RegenerationModel, CheckpointRestoreContinuesIdentically) {
  const core::Grid3 g{40, 40, 100, 0.1};
  const auto lab = testing::defect_lattice(g, 20, 12.0, 18.0, 20.0, 10, 3);
  RegenerationModel a(g, lab, 4);
  a.seed_initial_cells();
  std::vector<float> stim(a.element_grid().size(), 0.2f);
  for (int day = 1; day <= 10; ++day) a.step(day, stim);
  const auto state = a.save_state();
  RegenerationModel b(g, lab, 4);
  b.restore_state(state);
  EXPECT_TRUE(a.tissue() == b.tissue());
  for (int day = 11; day <= 16; ++day) {
    a.step(day, stim);
    b.step(day, stim);
  }
  EXPECT_TRUE(a.cells() == b.cells());
  EXPECT_TRUE(a.ages() == b.ages());
  auto bad = state;
  bad.pop_back();
  EXPECT_THROW(b.restore_state(bad), std::invalid_argument);
  bad = state;
  bad[0] = std::uint8_t(Cell::kMsc);  // site 0 is void
  EXPECT_THROW(b.restore_state(bad), std::invalid_argument);
}

}  // namespace
}  // namespace fgs::abm

namespace fgs::abm {
namespace {

TEST(RegenerationModel, MetricsAgreeWithADirectCount) {
  const core::Grid3 g{40, 40, 100, 0.1};
  const auto lab = testing::defect_lattice(g, 20, 12.0, 18.0, 20.0, 10, 3);
  RegenerationModel m(g, lab, 4);
  m.seed_initial_cells();
  std::vector<float> stim(m.element_grid().size());
  for (std::size_t e = 0; e < stim.size(); ++e) stim[e] = (e % 3 == 0) ? 0.005f : (e % 3 == 1 ? 0.2f : 2.0f);
  for (int day = 1; day <= 30; ++day) {
    m.step(day, stim);
    if (day % 10) continue;
    const Metrics met = m.metrics();
    std::array<std::size_t, kNumCellTypes> cells{};
    std::array<std::size_t, kNumTissueTypes> tis{};
    std::size_t pores = 0;
    for (std::size_t s = 0; s < g.size(); ++s) {
      ++cells[m.cells()[s]];
      if (lab[s] == L(core::Label::kPore)) {
        ++pores;
        ++tis[m.tissue()[s]];
        ASSERT_EQ(m.tissue()[s], std::uint8_t(matrix_of(Cell(m.cells()[s]))));
      }
    }
    ASSERT_EQ(met.pore_sites, pores);
    for (int t = 1; t < kNumCellTypes; ++t) EXPECT_EQ(met.cell_counts[t], cells[t]) << "day " << day;
    for (int t = 0; t < kNumTissueTypes; ++t)
      EXPECT_DOUBLE_EQ(met.scaffold_tissue_fractions[t], double(tis[t]) / double(pores));
    EXPECT_DOUBLE_EQ(met.ingrowth, double(tis[4]) / double(pores));
    EXPECT_GT(cells[std::size_t(Cell::kMatureOsteoblast)], 0u);
    EXPECT_GT(cells[std::size_t(Cell::kChondrocyte)], 0u);
  }
}

}  // namespace
}  // namespace fgs::abm

namespace fgs::abm {
namespace {

TEST(RegenerationModel, SurfaceGuidedMigrationStaysOnSurfaces) {
  // A scaffold floor at k = 0; MSCs start on it. Guided jumps only land on sites touching a surface,
  // so every MSC stays in layer k = 1; unguided ones spread upwards.
  const core::Grid3 g{32, 32, 32, 0.1};
  std::vector<std::uint8_t> lab(g.size(), L(core::Label::kPore));
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) lab[g.index(i, j, 0)] = L(core::Label::kScaffold);
  for (bool guided : {true, false}) {
    AbmOptions o = only(true, false, false, false);
    o.surface_guided_migration = guided;
    o.remove_cells_leaving_tissue = false;
    RegenerationModel m(g, lab, 4, o);
    for (int j = 2; j < 32; j += 4)
      for (int i = 2; i < 32; i += 4) m.place_cell(g.index(i, j, 1), Cell::kMsc);
    for (int day = 1; day <= 5; ++day) m.step(day, {});
    std::size_t off_floor = 0, moved = 0;
    for (int k = 0; k < 32; ++k)
      for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i) {
          if (!m.cells()[g.index(i, j, k)]) continue;
          off_floor += k != 1;
          moved += (i % 4 != 2) || (j % 4 != 2) || k != 1;
        }
    EXPECT_EQ(total_cells(m), 64u);
    EXPECT_GT(moved, 32u);
    if (guided) {
      EXPECT_EQ(off_floor, 0u);
    } else {
      EXPECT_GT(off_floor, 32u);
    }
  }
}

TEST(RegenerationModel, MigratingCellsLeavingTheTissueRegionAreRemoved) {
  // A thin slab of callus in void: with removal on, cells walking out are lost; off, conserved.
  const core::Grid3 g{24, 24, 24, 0.1};
  std::vector<std::uint8_t> lab(g.size(), L(core::Label::kVoid));
  for (int k = 10; k < 14; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) lab[g.index(i, j, k)] = L(core::Label::kCallus);
  for (bool remove : {true, false}) {
    AbmOptions o = only(true, false, false, false);
    o.surface_guided_migration = false;
    o.remove_cells_leaving_tissue = remove;
    RegenerationModel m(g, lab, 4, o);
    for (int j = 0; j < 24; j += 2)
      for (int i = 0; i < 24; i += 2) m.place_cell(g.index(i, j, 11), Cell::kMsc);
    for (int day = 1; day <= 3; ++day) m.step(day, {});
    if (remove) {
      EXPECT_LT(total_cells(m), 144u);
      EXPECT_GT(total_cells(m), 0u);
    } else {
      EXPECT_EQ(total_cells(m), 144u);
    }
  }
}

}  // namespace
}  // namespace fgs::abm

namespace fgs::abm {
namespace {

TEST(RegenerationModel, ThreadCountIndependentForEveryFeFactor) {
  // Lattice 30^3 with scaffold pillars and a cortical floor, k = 1, 2, 5 and both
  // roundings: 1 and 2 threads give the same state.
  const core::Grid3 g{30, 30, 30, 0.1};
  std::vector<std::uint8_t> lab(g.size(), L(core::Label::kPore));
  for (int k = 0; k < 30; ++k)
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 30; ++i) {
        if (k == 0) lab[g.index(i, j, k)] = L(core::Label::kCortical);
        else if (i % 7 < 2 && j % 7 < 2) lab[g.index(i, j, k)] = L(core::Label::kScaffold);
        else if (i > 26) lab[g.index(i, j, k)] = L(core::Label::kVoid);
      }
  for (int k : {1, 2, 5})
    for (auto rounding : {EventRounding::kFloor, EventRounding::kStochastic}) {
      std::vector<std::uint8_t> result[2];
      for (int threads : {1, 2}) {
        const int before = omp_get_max_threads();
        omp_set_num_threads(threads);
        AbmOptions o;
        o.rounding = rounding;
        RegenerationModel m(g, lab, k, o);
        for (int j = 0; j < 30; ++j)
          for (int i = 0; i < 30; ++i)
            if (lab[g.index(i, j, 1)] == L(core::Label::kPore)) m.place_cell(g.index(i, j, 1), Cell::kMsc, 3);
        std::vector<float> stim(m.element_grid().size());
        for (std::size_t e = 0; e < stim.size(); ++e) stim[e] = (e % 4 == 0) ? 2.0f : 0.3f;
        for (int day = 1; day <= 7; ++day) m.step(day, stim);
        omp_set_num_threads(before);
        result[threads - 1] = m.cells();
        // (k = 1 with floor rounding: floor(0.3 x 1) = 0, nothing ever differentiates.)
        if (k > 1 || rounding == EventRounding::kStochastic) {
          EXPECT_GT(std::count(result[threads - 1].begin(), result[threads - 1].end(),
                               std::uint8_t(Cell::kMatureOsteoblast)), 0)
              << "k " << k;
        }
      }
      EXPECT_TRUE(result[0] == result[1]) << "k " << k;
    }
}

TEST(RegenerationModel, ReducedActivityAfterTheGivenDay) {
  const core::Grid3 g{8, 8, 8, 0.1};
  AbmOptions o = only(false, false, true, false);
  o.differentiation_on_surfaces_only = false;
  o.reduced_activity_after_days = 10;
  o.reduced_activity_factor = 0.5;
  const std::vector<float> stim = {0.2f};
  for (int day : {10, 11}) {
    RegenerationModel m(g, testing::uniform_box(g, core::Label::kPore), 8, o);
    for (std::size_t s = 0; s < g.size(); ++s) m.place_cell(s, Cell::kMsc, 20);
    m.step(day, stim);
    // 512 MSCs: floor(0.3 x 512) = 153 on day 10, floor(0.15 x 512) = 76 after it.
    EXPECT_EQ(count(m, Cell::kMatureOsteoblast), day == 10 ? 153u : 76u);
  }
}

}  // namespace
}  // namespace fgs::abm

namespace fgs::abm {
namespace {

TEST(RegenerationModel, MarrowDepthLimitsTheMarrowCellSpace) {
  const core::Grid3 g{40, 40, 100, 0.1};
  const auto lab = testing::defect_lattice(g, 20, 12.0, 18.0, 20.0, 10, 3);
  AbmOptions o;
  o.marrow_depth_mm = 1.0;  // 10 layers from each bone end
  RegenerationModel m(g, lab, 4, o);
  const SeedSummary sum = m.seed_initial_cells();
  EXPECT_GT(sum.marrow_cells, 0u);
  for (int day = 1; day <= 12; ++day) m.step(day, {});
  std::size_t near = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (lab[s] != L(core::Label::kMarrow) || !m.cells()[s]) continue;
    const int k = int(s / (40 * 40));
    const int o_end = k < 50 ? 19 - k : k - 80;
    ASSERT_LT(o_end, 10) << "cell in excluded marrow at layer " << k;
    ++near;
  }
  EXPECT_GT(near, 0u);
  EXPECT_THROW(m.place_cell(g.index(20, 20, 0), Cell::kMsc), std::invalid_argument);  // deep marrow
}

}  // namespace
}  // namespace fgs::abm
