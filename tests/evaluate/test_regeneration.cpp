// A tiny coupled FE + cells run end to end: a Ø10 × 6 mm scaffold in a short plated defect, 1 mm FE
// elements, a few days. Checks the day loop's bookkeeping, determinism and the stimulus path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "abm/regeneration_model.hpp"
#include "abm/rules.hpp"
#include "defect/defect_spec.hpp"
#include "defect/materials.hpp"
#include "evaluate/regeneration.hpp"
#include "fem/poroelastic.hpp"
#include "geometry/design.hpp"
#include "io/defect_io.hpp"
#include "tiny_case.hpp"

namespace {

using namespace fgs;
using fgs::test::tiny_case;
using fgs::test::tiny_options;

}  // namespace

TEST(Regeneration, TinyCoupledRunKeepsItsBooks) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible) << c.infeasible_reason;
  EXPECT_NEAR(c.voxel_porosity, 0.45, 0.03);
  const auto run = evaluate::run_regeneration(c, tiny_options(1));
  const auto& ev = run.evaluation;
  ASSERT_EQ(ev.ingrowth_percent.size(), 10u);
  ASSERT_EQ(run.days.size(), 10u);
  EXPECT_GT(ev.peak_von_mises_MPa, 0.0);
  EXPECT_GE(ev.peak_von_mises_MPa, ev.p999_von_mises_MPa);
  EXPECT_GE(ev.p999_von_mises_MPa, ev.p99_von_mises_MPa);
  // FE updates on days 3, 6, 9 (first 3, every 3): one day-0 solve + three stimulus solves.
  EXPECT_EQ(run.fe_solves, 3);
  for (const auto& d : run.days) EXPECT_EQ(d.fe_update, d.day == 3 || d.day == 6 || d.day == 9) << d.day;
  // Seeded MSCs exist from day 0 and multiply.
  EXPECT_GT(run.days[0].cells[1], 0u);
  EXPECT_GT(run.days[9].cells[1], run.days[0].cells[1]);
  // Stimulus bands of the pore elements are fractions summing to 1 on update days.
  double sum = 0;
  for (double b : run.days[3].pore_band_fractions) sum += b;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  // Two sections (x–z, y–z) on each of the two snapshot days.
  ASSERT_EQ(run.snapshots.size(), 4u);
  EXPECT_EQ(run.snapshots[2].day, 9);
  EXPECT_EQ(run.snapshots[2].plane, evaluate::SectionPlane::kXZ);
  EXPECT_EQ(run.snapshots[3].plane, evaluate::SectionPlane::kYZ);
  for (const auto& s : run.snapshots)
    EXPECT_EQ(s.codes.size(), std::size_t(s.width) * s.height);
}

TEST(Regeneration, TissueSectionsRunThroughPoreCentresNotTheStrutWallOnTheAxis) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible) << c.infeasible_reason;
  auto o = tiny_options(1);
  o.fidelity.horizon_days = 0;
  o.snapshot_days = {0};
  const auto run = evaluate::run_regeneration(c, o);
  ASSERT_EQ(run.snapshots.size(), 2u);
  const core::Grid3& g = c.model.lattice;
  // Pore sites of the defect's rows on the plane of lattice index q, normal y (x–z) or x (y–z).
  auto pore_sites = [&](bool xz, int q) {
    std::size_t n = 0;
    for (int k = c.model.defect_k0; k < c.model.defect_k1; ++k)
      for (int t = 0; t < (xz ? g.nx : g.ny); ++t)
        n += c.model.labels[xz ? g.index(t, q, k) : g.index(q, t, k)] == std::uint8_t(core::Label::kPore);
    return n;
  };
  for (const auto& s : run.snapshots) {
    const bool xz = s.plane == evaluate::SectionPlane::kXZ;
    const double origin = g.origin[xz ? 1 : 0];
    const int q = int(std::lround((s.offset_mm - origin) / g.h - 0.5));
    const int on_axis = int(std::floor(-origin / g.h));  // the first plane at a positive coordinate
    // The struts lie on the axis: the plane there cuts a strut wall, the chosen one a row of pores.
    EXPECT_GT(pore_sites(xz, q), pore_sites(xz, on_axis)) << (xz ? "x-z" : "y-z");
    EXPECT_LE(std::abs(s.offset_mm), 5.0 + g.h);
  }
  // The cubic lattice is symmetric under x <-> y: both sections lie at the same distance.
  EXPECT_EQ(run.snapshots[0].offset_mm, run.snapshots[1].offset_mm);
}

TEST(Regeneration, BothStimulusModelsRunAndDifferByTheFluidTerm) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  auto drained_options = tiny_options(1);
  drained_options.fidelity.stimulus = evaluate::StimulusModel::kElasticDrained;
  const auto poro = evaluate::run_regeneration(c, tiny_options(1));
  const auto drained = evaluate::run_regeneration(c, drained_options);
  ASSERT_EQ(drained.fe_solves, 3);
  // Same seed, same day-0 state: the stimulus of the first update is where the models part.
  EXPECT_GT(poro.days[3].mean_stimulus_pores, 0.0);
  EXPECT_GT(drained.days[3].mean_stimulus_pores, 0.0);
  EXPECT_NE(poro.days[3].mean_stimulus_pores, drained.days[3].mean_stimulus_pores);
  EXPECT_EQ(poro.days[2].cells, drained.days[2].cells);
}

TEST(Regeneration, SameSeedSameNumbersOtherSeedOtherCells) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  const auto a = evaluate::run_regeneration(c, tiny_options(7));
  const auto b = evaluate::run_regeneration(c, tiny_options(7));
  const auto other = evaluate::run_regeneration(c, tiny_options(8));
  EXPECT_EQ(a.evaluation.ingrowth_percent, b.evaluation.ingrowth_percent);
  for (std::size_t d = 0; d < a.days.size(); ++d) EXPECT_EQ(a.days[d].cells, b.days[d].cells);
  EXPECT_EQ(a.snapshots[2].codes, b.snapshots[2].codes);
  EXPECT_NE(a.snapshots[2].codes, other.snapshots[2].codes);
}

// A solve that does not converge is an expected failure of some designs: the day loop stops there
// and says so in its status (the search records the design as infeasible), it does not throw.
TEST(Regeneration, ASolveThatDoesNotConvergeEndsTheRunWithAStatus) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  auto o = tiny_options(1);
  o.poro.max_iterations = 1;  // MINRES cannot reach the tolerance in one iteration
  const auto run = evaluate::run_regeneration(c, o);
  EXPECT_EQ(run.status, core::SolveStatus::kNotConverged);
  EXPECT_NE(run.failure.find("poroelastic solve did not converge on day 3"), std::string::npos) << run.failure;
  EXPECT_FALSE(run.evaluation.feasible);
  EXPECT_EQ(run.evaluation.infeasible_reason, run.failure);
  ASSERT_EQ(run.days.size(), 3u);  // days 0-2: the run stopped at the first FE update
  EXPECT_EQ(run.fe_solves, 0);
  const auto fine = evaluate::run_regeneration(c, tiny_options(1));
  EXPECT_EQ(fine.status, core::SolveStatus::kConverged);
  EXPECT_TRUE(fine.failure.empty());
  for (int d = 0; d < 3; ++d) EXPECT_EQ(run.days[d].cells, fine.days[d].cells) << d;
}

TEST(Regeneration, OptionsAreValidatedByName) {
  auto o = tiny_options(1);
  EXPECT_TRUE(o.validate().ok());
  o.moving_average_days = 0;
  EXPECT_EQ(o.validate().key, "moving_average_days");
  o = tiny_options(1);
  o.poro.multigrid.smoother_degree = 0;  // nested options name their path
  EXPECT_EQ(o.validate().key, "poro.multigrid.smoother_degree");
  o = tiny_options(1);
  o.abm.msc_apoptosis = -1;
  EXPECT_EQ(o.validate().key, "abm.msc_apoptosis");
  // The run refuses them with the same key.
  try {
    (void)evaluate::run_regeneration(tiny_case(), o);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.key(), "abm.msc_apoptosis");
  }
}

TEST(Regeneration, ResumedFromACheckpointGivesTheUninterruptedNumbers) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  std::vector<evaluate::RegenerationState> saved;
  evaluate::CheckpointHooks save;
  save.every_days = 4;
  save.save = [&](const evaluate::RegenerationState& s) { saved.push_back(s); };
  const auto options = tiny_options(3);
  const auto whole = evaluate::run_regeneration(c, options, {}, save);
  ASSERT_EQ(saved.size(), 2u);  // days 4 and 8
  EXPECT_EQ(saved[0].day, 4);
  evaluate::CheckpointHooks resume;
  resume.resume = &saved[0];
  const auto resumed = evaluate::run_regeneration(c, options, {}, resume);
  EXPECT_EQ(resumed.evaluation.ingrowth_percent, whole.evaluation.ingrowth_percent);
  ASSERT_EQ(resumed.days.size(), whole.days.size());
  for (std::size_t d = 0; d < whole.days.size(); ++d) {
    EXPECT_EQ(resumed.days[d].cells, whole.days[d].cells) << d;
    EXPECT_EQ(resumed.days[d].mean_stimulus_pores, whole.days[d].mean_stimulus_pores) << d;
  }
  ASSERT_EQ(resumed.snapshots.size(), whole.snapshots.size());
  for (std::size_t i = 0; i < whole.snapshots.size(); ++i) {
    EXPECT_EQ(resumed.snapshots[i].codes, whole.snapshots[i].codes) << i;
    EXPECT_EQ(resumed.snapshots[i].offset_mm, whole.snapshots[i].offset_mm) << i;
  }
  EXPECT_EQ(resumed.fe_solves, whole.fe_solves);
  // The regional records: every day's counts, the checkpoint's days and the resumed ones.
  ASSERT_EQ(whole.regional.days(), whole.days.size());
  EXPECT_EQ(saved[0].run.regional.days(), 5u);  // days 0..4
  EXPECT_EQ(resumed.regional.mature, whole.regional.mature);
  ASSERT_EQ(resumed.regional.bins.size(), whole.regional.bins.size());
  for (std::size_t b = 0; b < whole.regional.bins.size(); ++b)
    EXPECT_EQ(resumed.regional.bins[b].pore_sites, whole.regional.bins[b].pore_sites) << b;
}

TEST(Regeneration, ExtrapolatedStimulusIsTheLineThroughTwoUpdatesClampedAtZero) {
  std::vector<float> out;
  evaluate::extrapolate_stimulus({1.0f, 0.5f, 2.0f}, {0.5f, 1.0f, 2.0f}, 2.0f / 3.0f, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_FLOAT_EQ(out[0], 1.0f + 2.0f / 3.0f * 0.5f);
  EXPECT_FLOAT_EQ(out[1], 0.5f - 2.0f / 3.0f * 0.5f);
  EXPECT_FLOAT_EQ(out[2], 2.0f);
  evaluate::extrapolate_stimulus({0.1f}, {1.0f}, 1.0f, out);
  EXPECT_EQ(out[0], 0.0f);  // a falling S stops at zero
}

// The tiny run updates on days 3, 6 and 9: days 7 and 8 are the only ones with two updates behind
// them, so the two rules agree up to day 6 (in this tiny run the cells do not react to the
// difference on days 7-8 either). A checkpoint after day 7 must carry both updates, or the resumed
// day 8 would act on the held stimulus.
TEST(Regeneration, ExtrapolatedStimulusNeedsTwoUpdatesAndSurvivesAResume) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  auto hold = tiny_options(3);
  hold.fidelity.between_updates = evaluate::StimulusBetweenUpdates::kHold;
  const auto held = evaluate::run_regeneration(c, hold);
  auto options = tiny_options(3);
  options.fidelity.between_updates = evaluate::StimulusBetweenUpdates::kExtrapolate;
  std::vector<evaluate::RegenerationState> saved;
  evaluate::CheckpointHooks save;
  save.every_days = 7;
  save.save = [&](const evaluate::RegenerationState& s) { saved.push_back(s); };
  const auto whole = evaluate::run_regeneration(c, options, {}, save);
  ASSERT_EQ(whole.days.size(), held.days.size());
  for (int d = 0; d <= 6; ++d) EXPECT_EQ(whole.days[std::size_t(d)].cells, held.days[std::size_t(d)].cells) << d;
  ASSERT_EQ(saved.size(), 1u);
  EXPECT_EQ(saved[0].stimulus_day, 6);
  EXPECT_EQ(saved[0].previous_stimulus_day, 3);
  EXPECT_EQ(saved[0].previous_stimulus.size(), saved[0].stimulus.size());
  evaluate::CheckpointHooks resume;
  resume.resume = &saved[0];
  const auto resumed = evaluate::run_regeneration(c, options, {}, resume);
  ASSERT_EQ(resumed.days.size(), whole.days.size());
  for (std::size_t d = 0; d < whole.days.size(); ++d) EXPECT_EQ(resumed.days[d].cells, whole.days[d].cells) << d;
  EXPECT_EQ(resumed.evaluation.ingrowth_percent, whole.evaluation.ingrowth_percent);
}

TEST(Regeneration, BandErrorIsThePoreSiteShareInAnotherStimulusBand) {
  // Bands (Table 3): mature bone up to 0.53, immature bone up to 1. Element 1 crosses 0.53, element
  // 2 moves inside its band, element 3 crosses but holds no pore sites.
  const std::vector<float> predicted{0.4f, 0.5f, 2.0f, 0.2f};
  const std::vector<float> actual{0.45f, 0.6f, 2.5f, 0.9f};
  const std::vector<float> pore{1.0f, 0.5f, 0.5f, 0.0f};
  EXPECT_DOUBLE_EQ(evaluate::band_error(predicted, actual, pore), 0.5 / 2.0);
  EXPECT_EQ(evaluate::band_error(actual, actual, pore), 0.0);
  EXPECT_EQ(evaluate::band_error(predicted, actual, std::vector<float>(4, 0.0f)), 0.0);
}

TEST(Regeneration, NextFeIntervalScalesByTheErrorsOrderWithinItsBounds) {
  // Extrapolated (order 2): four times the tolerance halves the interval; a quarter doubles it.
  EXPECT_EQ(evaluate::next_fe_interval(4, 0.04, 0.01, 2, 9), 2);
  EXPECT_EQ(evaluate::next_fe_interval(4, 0.0025, 0.01, 2, 9), 8);
  EXPECT_EQ(evaluate::next_fe_interval(3, 0.0075, 0.01, 2, 9), 3);  // 3 * 1.155, floored
  // Held (order 1): the interval follows the error linearly.
  EXPECT_EQ(evaluate::next_fe_interval(6, 0.02, 0.01, 1, 9), 3);
  // At most doubled, at least a day, at most max_days; no error: doubled.
  EXPECT_EQ(evaluate::next_fe_interval(3, 1e-9, 0.01, 2, 9), 6);
  EXPECT_EQ(evaluate::next_fe_interval(3, 0.0, 0.01, 2, 5), 5);
  EXPECT_EQ(evaluate::next_fe_interval(2, 0.9, 0.001, 2, 9), 1);
}

// The adaptive interval on the tiny run: the updates fall where next_fe_interval puts them from the
// band errors the run records, and a checkpoint between two updates carries the next update's day.
// The tiny run's bands do not move before day 10 (error 0: the interval grows to max_days); a
// tolerance below its first non-zero error then shrinks the interval to a day.
TEST(Regeneration, AdaptiveFeIntervalFollowsTheRecordedBandErrorsAndSurvivesAResume) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  constexpr double kTolerance = 1e-4;
  auto options = tiny_options(3);
  options.fidelity.horizon_days = 13;
  options.fidelity.first_fe_update_day = 2;
  options.fidelity.fe_update_every_days = 2;
  options.fidelity.fe_update_tolerance = kTolerance;
  options.fidelity.fe_update_max_days = 4;
  std::vector<evaluate::RegenerationState> saved;
  evaluate::CheckpointHooks save;
  save.every_days = 9;
  save.save = [&](const evaluate::RegenerationState& s) { saved.push_back(s); };
  const auto run = evaluate::run_regeneration(c, options, {}, save);
  int next = 2, last = 0, updates = 0;
  bool shrank = false;
  for (const auto& d : run.days) {
    ASSERT_EQ(d.fe_update, d.day == next) << "day " << d.day;
    if (!d.fe_update) continue;
    // Extrapolated (order 2) once two updates lie behind; the first interval is the fixed one.
    const int interval = updates == 0 ? 2 : evaluate::next_fe_interval(d.day - last, d.band_error, kTolerance,
                                                                       updates >= 2 ? 2 : 1, 4);
    shrank = shrank || (d.band_error > 0 && interval < d.day - last);
    next = d.day + interval;
    last = d.day;
    ++updates;
  }
  EXPECT_TRUE(shrank);
  ASSERT_EQ(saved.size(), 1u);  // day 9, between the updates of days 8 and 12
  EXPECT_EQ(saved[0].next_fe_day, 12);
  evaluate::CheckpointHooks resume;
  resume.resume = &saved[0];
  const auto resumed = evaluate::run_regeneration(c, options, {}, resume);
  ASSERT_EQ(resumed.days.size(), run.days.size());
  for (std::size_t d = 0; d < run.days.size(); ++d) {
    EXPECT_EQ(resumed.days[d].fe_update, run.days[d].fe_update) << d;
    EXPECT_EQ(resumed.days[d].cells, run.days[d].cells) << d;
  }
  EXPECT_EQ(resumed.evaluation.ingrowth_percent, run.evaluation.ingrowth_percent);
}

TEST(Regeneration, TissuePropertiesUpdatedByElementEqualAFullAverage) {
  const auto& c = tiny_case();
  ASSERT_TRUE(c.feasible);
  abm::AbmOptions ao;
  ao.seed = 3;
  abm::RegenerationModel cells(c.model.lattice, c.model.labels, 10, ao);
  cells.seed_initial_cells();
  // A stimulus in the mature-bone band everywhere: MSCs differentiate, so tissue changes daily.
  const std::vector<float> s(cells.element_grid().size(), 0.6f);
  evaluate::TissueProperties incremental(c.model, 10);
  incremental.reset(cells);
  int changed_days = 0;
  for (int day = 1; day <= 12; ++day) {
    cells.step(day, day >= 3 ? std::span<const float>(s) : std::span<const float>());
    const auto& a = incremental.update(cells);
    evaluate::TissueProperties full(c.model, 10);
    const auto& b = full.reset(cells);
    const auto pa = defect::property_arrays(a);
    const auto pb = defect::property_arrays(b);
    for (std::size_t f = 0; f < pa.size(); ++f) ASSERT_EQ(*pa[f], *pb[f]) << "day " << day << " array " << f;
    changed_days += std::count(cells.tissue_changed().begin(), cells.tissue_changed().end(), 1) > 0;
  }
  EXPECT_GT(changed_days, 5);
}

TEST(Regeneration, MinresAtTheProductionToleranceMatchesTheDirectSolverOnAPlatedModel) {
  // The poroelastic problems the day loop builds for the tiny plated defect (plate, screws, callus,
  // scaffold, tissue from real cell days), each solved by MINRES at the default tolerance and by
  // the direct solver: the stimulus S stays within 0.5 % of its largest value of the direct one's
  // (measured: 0.31 % and 0.27 %), and at most 0.2 % of the elements fall in another Table 3 band
  // (measured: 1 and 2 of 1776, elements whose S lies that close to a band bound). Identical bands
  // everywhere would need a tighter tolerance than the production one (docs/model.md).
  evaluate::RegenerationOptions o = tiny_options(1);
  std::vector<fem::PoroelasticProblem> problems;
  o.on_poroelastic_problem = [&](int, const fem::PoroelasticProblem& p) { problems.push_back(p); };
  (void)evaluate::run_regeneration(tiny_case(), o);
  ASSERT_GE(problems.size(), 2u);
  fem::PoroelasticOptions direct, iterative;
  direct.linear_solver = fem::PoroLinearSolver::kDirect;
  iterative.linear_solver = fem::PoroLinearSolver::kMinres;  // default relative_tolerance
  for (std::size_t u : {std::size_t(0), problems.size() - 1}) {
    const auto a = fem::solve_poroelastic(problems[u], direct);
    const auto b = fem::solve_poroelastic(problems[u], iterative);
    ASSERT_EQ(a.status, core::SolveStatus::kConverged);
    ASSERT_EQ(b.status, core::SolveStatus::kConverged);
    EXPECT_GT(b.iterations, 0);
    ASSERT_EQ(a.octahedral_shear_strain.size(), b.octahedral_shear_strain.size());
    double s_max = 0, ds_max = 0;
    std::size_t other_band = 0, stimulated = 0;
    for (std::size_t e = 0; e < a.octahedral_shear_strain.size(); ++e) {
      const double sa = abm::stimulus(a.octahedral_shear_strain[e], a.fluid_velocity_mm_per_s[e]);
      const double sb = abm::stimulus(b.octahedral_shear_strain[e], b.fluid_velocity_mm_per_s[e]);
      s_max = std::max(s_max, sa);
      ds_max = std::max(ds_max, std::abs(sa - sb));
      stimulated += sa > 0;
      other_band += abm::phenotype_for(sa) != abm::phenotype_for(sb);
    }
    EXPECT_GT(stimulated, 0u) << "update " << u;
    EXPECT_LT(ds_max, 5e-3 * s_max) << "update " << u << ": " << ds_max << " of " << s_max;
    EXPECT_LE(double(other_band), 2e-3 * double(stimulated))
        << "update " << u << ": " << other_band << " of " << stimulated;
  }
}

namespace {

TEST(Regeneration, TheDefectsCellSourcesSeedTheRun) {
  // The defect's [cells] reach the cell model: the default sources seed marrow and periosteum only;
  // with the cortical end faces switched on, the run also seeds in front of each cut cortex and
  // differs from the default one.
  evaluate::RegenerationOptions o = tiny_options(1);
  o.fidelity.horizon_days = 2;  // before the first FE update: the cells alone
  o.snapshot_days = {};
  const auto base = evaluate::run_regeneration(test::tiny_case(), o);
  EXPECT_GT(base.seeded.marrow_cells, 0u);
  EXPECT_EQ(base.seeded.end_face_cells, 0u);
  evaluate::ScaffoldCase faces = test::tiny_case();
  faces.model.spec.cells.seed_cortical_end_faces = true;
  const auto with_faces = evaluate::run_regeneration(faces, o);
  EXPECT_GT(with_faces.seeded.end_face_cells, 0u);
  EXPECT_EQ(with_faces.seeded.marrow_cells, base.seeded.marrow_cells);
  EXPECT_EQ(with_faces.seeded.periosteal_cells, base.seeded.periosteal_cells);
  const auto msc = std::size_t(abm::Cell::kMsc);
  EXPECT_GT(with_faces.days.front().cells[msc], base.days.front().cells[msc]);
}

}  // namespace
