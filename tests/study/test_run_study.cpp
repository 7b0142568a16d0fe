#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/csv.hpp"
#include "io/design_io.hpp"
#include "io/run_folder.hpp"
#include "io/study_io.hpp"
#include "search/cache.hpp"
#include "study/run.hpp"

using namespace fgs;
namespace fs = std::filesystem;

namespace {
const fs::path kStudies = fs::path(FGS_SOURCE_DIR) / "designs" / "studies";

/// Cheap analytic stand-in for the evaluator: larger pores give more ingrowth and more stress.
evaluate::Evaluation stand_in(const geometry::Design& d, const evaluate::Fidelity& f,
                              std::atomic<long>* calls) {
  if (calls) calls->fetch_add(1);
  evaluate::Evaluation e;
  e.horizon_days = f.horizon_days;
  const double a = d.profile.axial.start, b = d.profile.axial.end, r = d.profile.radial.end;
  const double final = 40 * std::sqrt(0.5 * (a + b) * r) * f.horizon_days / 150.0;
  for (int day = 0; day <= f.horizon_days; ++day)
    e.ingrowth_percent.push_back(final * day / std::max(1, f.horizon_days));
  e.immature_percent.assign(f.horizon_days + 1, 0.0);
  e.peak_von_mises_MPa = 40 + 25 * (a + b) * r * r;
  e.p99_von_mises_MPa = 0.6 * e.peak_von_mises_MPa;
  e.p999_von_mises_MPa = 0.8 * e.peak_von_mises_MPa;
  e.porosity_target = d.closure.target_porosity;
  e.porosity_model = d.closure.target_porosity;
  return e;
}

/// Run `s` with its cache beside the run folder (as the CLI does) and write the run folder.
study::StudyResult run_into(const study::Study& s, const study::DesignEvaluator& evaluator,
                            const fs::path& out, int threads, bool pareto = true,
                            const std::string& subcommand = "pareto") {
  search::FileCache cache(out.string() + ".cache");
  study::RunOptions o;
  o.pareto = pareto;
  o.threads = threads;
  const study::StudyResult r = study::run_study(s, evaluator, cache, o);
  io::write_study_run(s, r, {out, out.string() + ".cache", subcommand, threads});
  return r;
}
}  // namespace

TEST(StudyRun, ParetoRunWritesOutputsAndResumesFromCache) {
  study::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.resize(2);  // keep the test short
  s.closure_panels = 16;
  s.pareto.anchor_search.max_evaluations = 8;
  s.pareto.sweep_search.max_evaluations = 8;
  study::Fidelity full;  // multi-fidelity: the front again at 150 days
  full.fidelity.horizon_days = 150;
  full.fidelity.fe_element_mm = 0.5;
  s.final_fidelity = full;
  std::atomic<long> calls{0};
  const study::DesignEvaluator evaluator = [&calls](const porosity::ClosureResult& c,
                                                 const evaluate::Fidelity& f) {
    return stand_in(c.design, f, &calls);
  };
  const fs::path out = fs::path(FGS_BINARY_DIR) / "test-study-io" / "run";
  fs::remove_all(out);  // only this test's folder: ctest -j runs the sibling tests at the same time
  const study::StudyResult first = run_into(s, evaluator, out, 2);
  EXPECT_NE(first.status, core::SolveStatus::kInfeasible);
  EXPECT_GE(first.front.size(), 6u);
  EXPECT_GT(first.hypervolume, 0.5);
  EXPECT_GT(first.hypervolume_final, 0.0);
  for (const char* f : {"history.csv", "pareto.csv", "front.svg", "front.png", "summary.json",
                        "manifest.json", "designs/front_00.toml"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_TRUE(fs::exists(out.string() + ".cache"));
  // Every front member is a valid design file at the target porosity.
  const geometry::Design member = io::load_design((out / "designs/front_00.toml").string());
  EXPECT_DOUBLE_EQ(member.closure.target_porosity, 0.45);
  const auto rows = io::parse_csv(io::read_file(out / "pareto.csv"));
  EXPECT_EQ(rows.size(), first.front.size() + 1);
  const auto history = io::parse_csv(io::read_file(out / "history.csv"));
  EXPECT_GT(history.size(), rows.size());
  const std::string pareto_first = io::read_file(out / "pareto.csv");

  const long fresh = calls.load();
  const study::StudyResult second = run_into(s, evaluator, out, 2);
  EXPECT_EQ(calls.load(), fresh);  // everything came from the cache
  EXPECT_EQ(second.evaluations, 0);
  EXPECT_EQ(io::read_file(out / "pareto.csv"), pareto_first);
  EXPECT_EQ(second.hypervolume, first.hypervolume);
}

TEST(StudyRun, SingleObjectiveSearchRespectsConstraint) {
  study::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.clear();
  s.final_fidelity.reset();
  s.closure_panels = 16;
  s.objectives = {"ingrowth"};
  s.constraints = {{"peak_von_mises", 150.0, std::nullopt}};
  s.search.max_evaluations = 40;
  const fs::path out = fs::path(FGS_BINARY_DIR) / "test-study-io" / "search";
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  const study::StudyResult r = run_into(
      s, [](const porosity::ClosureResult& c, const evaluate::Fidelity& f) { return stand_in(c.design, f, nullptr); },
      out, 0, false, "search");
  ASSERT_NE(r.status, core::SolveStatus::kInfeasible) << r.message;
  const auto rows = io::parse_csv(io::read_file(out / "best.csv"));
  ASSERT_EQ(rows.size(), 2u);
  // Columns: member, 3 variables, closure value, ingrowth.
  const double a = std::stod(rows[1][1]), b = std::stod(rows[1][2]), f = std::stod(rows[1][3]);
  EXPECT_LE(40 + 25 * (a + b) * f * f, 150.0 * (1 + 1e-5));
  EXPECT_TRUE(fs::exists(out / "designs/best_00.toml"));
}

TEST(StudyRun, SameFrontWhateverTheThreadCountAndAfterAnInterruption) {
  study::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.clear();
  s.final_fidelity.reset();
  s.closure_panels = 16;
  s.pareto.subproblems = 4;
  s.pareto.anchor_search.max_evaluations = 6;
  s.pareto.sweep_search.max_evaluations = 6;
  const fs::path root = fs::path(FGS_BINARY_DIR) / "test-study-io" / "threads";
  fs::remove_all(root);
  auto run_with = [&](int threads, const std::string& name, long interrupt_after,
                      std::atomic<long>& calls) {
    return run_into(
        s,
        [&calls, interrupt_after](const porosity::ClosureResult& c, const evaluate::Fidelity& f) {
          if (interrupt_after >= 0 && calls.load() >= interrupt_after)
            throw std::runtime_error("interrupted");
          return stand_in(c.design, f, &calls);
        },
        root / name, threads);
  };
  std::atomic<long> one_calls{0}, two_calls{0};
  run_with(1, "one", -1, one_calls);
  run_with(2, "two", -1, two_calls);
  EXPECT_EQ(io::read_file(root / "one" / "pareto.csv"), io::read_file(root / "two" / "pareto.csv"));

  // Interrupted half-way: no run folder, the cache keeps what was evaluated, the rerun does the rest.
  std::atomic<long> calls{0};
  const long half = one_calls.load() / 2;
  EXPECT_THROW(run_with(1, "interrupted", half, calls), std::runtime_error);
  EXPECT_FALSE(fs::exists(root / "interrupted"));
  calls = 0;
  run_with(1, "interrupted", -1, calls);
  EXPECT_EQ(calls.load(), one_calls.load() - half);
  EXPECT_EQ(io::read_file(root / "interrupted" / "pareto.csv"), io::read_file(root / "one" / "pareto.csv"));
}

TEST(StudyRun, EveryInputThatChangesAnOutcomeChangesTheCacheKey) {
  // A rerun into the same folder must re-evaluate when any input changed: a stale cache hit is a
  // silent wrong answer (results computed under the old load, objectives or model).
  study::Study base = io::load_study((kStudies / "femur_axial_radial.toml").string());
  base.references.clear();
  base.final_fidelity.reset();
  base.closure_panels = 16;
  base.pareto.initial_samples = 3;
  base.pareto.subproblems = 2;
  base.pareto.anchor_search.max_evaluations = 3;
  base.pareto.sweep_search.max_evaluations = 3;
  const fs::path out = fs::path(FGS_BINARY_DIR) / "test-study-io" / "stale" / "run";
  fs::remove_all(out.parent_path());
  std::atomic<long> calls{0};
  const study::DesignEvaluator evaluator = [&calls](const porosity::ClosureResult& c,
                                                 const evaluate::Fidelity& f) {
    return stand_in(c.design, f, &calls);
  };
  auto fresh_evaluations = [&](const study::Study& s) {
    calls = 0;
    run_into(s, evaluator, out, 1);
    return calls.load();
  };
  ASSERT_GT(fresh_evaluations(base), 0);
  EXPECT_EQ(fresh_evaluations(base), 0);  // nothing changed: all from the cache

  const std::vector<std::pair<std::string, std::function<void(study::Study&)>>> edits = {
      {"load.axial_N", [](study::Study& s) { s.defect.load.axial_N *= 2; }},
      {"materials.granulation.youngs_MPa", [](study::Study& s) { s.defect.materials.granulation.youngs_MPa *= 2; }},
      {"callus.overlap_mm", [](study::Study& s) { s.defect.callus_overlap_mm += 1; }},
      {"cells.seed_cortical_end_faces", [](study::Study& s) { s.defect.cells.seed_cortical_end_faces = true; }},
      {"objectives", [](study::Study& s) { s.objectives[1] = "p99_von_mises"; }},
      {"constraints", [](study::Study& s) { s.constraints.push_back({"peak_von_mises", 500.0, std::nullopt}); }},
      {"fidelity.horizon_days", [](study::Study& s) { s.fidelity.fidelity.horizon_days += 3; }},
      {"fidelity.stimulus", [](study::Study& s) { s.fidelity.fidelity.stimulus = evaluate::StimulusModel::kPoroelastic; }},
      {"fidelity.seeds", [](study::Study& s) { s.fidelity.seeds = {7}; }},
      {"model version", [](study::Study& s) { s.model_version += "-next"; }},
  };
  for (const auto& [what, edit] : edits) {
    study::Study changed = base;
    edit(changed);
    EXPECT_GT(fresh_evaluations(changed), 0) << what << ": a changed input was served from the cache";
  }
  // The name and description of the defect do not change an outcome.
  study::Study renamed = base;
  renamed.defect.name = "renamed";
  EXPECT_EQ(fresh_evaluations(renamed), 0);
}

TEST(StudyRun, RemoteEvaluationGivesTheSameRunAsLocal) {
  // A farm backend only moves evaluations elsewhere: the search, keys and result stay the same.
  study::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.resize(1);
  s.closure_panels = 16;
  s.pareto.subproblems = 2;
  s.pareto.anchor_search.max_evaluations = 4;
  s.pareto.sweep_search.max_evaluations = 4;
  study::Fidelity longer;
  longer.fidelity.horizon_days = 90;
  s.final_fidelity = longer;
  const study::DesignEvaluator evaluator = [](const porosity::ClosureResult& c, const evaluate::Fidelity& f) {
    return stand_in(c.design, f, nullptr);
  };
  const fs::path root = fs::path(FGS_BINARY_DIR) / "test-study-run" / "remote";
  fs::remove_all(root);
  const study::StudyResult local = run_into(s, evaluator, root / "local", 2);

  const study::ResolvedObjectives resolved = study::resolve_objectives(s);
  std::atomic<long> requests{0};
  search::MemoryCache cache;
  study::RunOptions o;
  o.threads = 2;
  o.remote = [&](const study::EvaluationRequest& r) {
    requests.fetch_add(1);
    return study::serve_request(s, resolved, evaluator, r);
  };
  const study::StudyResult remote = study::run_study(
      s, [](const porosity::ClosureResult&, const evaluate::Fidelity&) -> evaluate::Evaluation {
        ADD_FAILURE() << "a run with a remote backend evaluated locally";
        return {};
      },
      cache, o);
  io::write_study_run(s, remote, {root / "remote", "", "pareto", 2});
  EXPECT_GT(requests.load(), 0);
  EXPECT_EQ(remote.evaluations, local.evaluations);
  EXPECT_EQ(remote.hypervolume, local.hypervolume);
  EXPECT_EQ(io::read_file(root / "remote" / "pareto.csv"), io::read_file(root / "local" / "pareto.csv"));
  ASSERT_EQ(remote.references.size(), 1u);
  EXPECT_EQ(remote.references[0].objectives, local.references[0].objectives);
  EXPECT_EQ(remote.references[0].final_objectives, local.references[0].final_objectives);
}

TEST(StudyRun, BayesStudyFindsAFrontWhateverTheThreadCount) {
  // The default study's method on the analytic stand-in: a front from a small budget, the same at 1
  // and 2 threads (synchronous batches of fixed size), every evaluation cached for a rerun.
  study::Study s = io::load_study((kStudies / "femur_poroelastic.toml").string());
  s.references.clear();
  s.closure_panels = 16;
  s.bayes.max_evaluations = 16;
  const fs::path root = fs::path(FGS_BINARY_DIR) / "test-study-run" / "bayes";
  fs::remove_all(root);
  std::atomic<long> calls{0};
  const study::DesignEvaluator evaluator = [&calls](const porosity::ClosureResult& c,
                                                    const evaluate::Fidelity& f) {
    return stand_in(c.design, f, &calls);
  };
  const study::StudyResult one = run_into(s, evaluator, root / "one", 1);
  const long fresh = calls.load();
  EXPECT_EQ(one.history.size(), 16u);
  EXPECT_GE(one.front.size(), 4u);
  EXPECT_GT(one.hypervolume, 0.3);
  const study::StudyResult two = run_into(s, evaluator, root / "two", 2);
  EXPECT_EQ(io::read_file(root / "one" / "pareto.csv"), io::read_file(root / "two" / "pareto.csv"));
  calls = 0;
  const study::StudyResult again = run_into(s, evaluator, root / "one", 2);
  EXPECT_EQ(calls.load(), 0) << "a rerun evaluated again";
  EXPECT_EQ(again.hypervolume, one.hypervolume);
  // Every one of the 16 evaluations is paid for by the evaluator unless the cheap closure screened
  // the candidate out first (feasibility before cost).
  const long screened = std::count_if(one.history.begin(), one.history.end(),
                                      [](const study::Point& p) { return !p.solved; });
  EXPECT_EQ(one.evaluations, 16);
  EXPECT_EQ(fresh + screened, 16);
}

TEST(StudyRun, SeedsFromTheFirstSeedKeepTheirCountAndChangeTheKey) {
  // --seed S in search and pareto: each fidelity's seed list counts up from S, like evaluate's replicates.
  study::Study s = io::load_study((kStudies / "femur_poroelastic.toml").string());
  s.fidelity.seeds = {1, 2, 3};
  const study::Study shifted = study::with_seeds_from(s, 7);
  EXPECT_EQ(shifted.fidelity.seeds, (std::vector<std::uint64_t>{7, 8, 9}));
  if (s.final_fidelity) {
    EXPECT_EQ(shifted.final_fidelity->seeds.front(), 7u);
  }
  EXPECT_NE(study::study_cache_key(s, nullptr, {}, s.fidelity),
            study::study_cache_key(shifted, nullptr, {}, shifted.fidelity));
}

TEST(StudyRun, ARequestCarryingItsClosureIsNotClosedAgain) {
  // A farm's worker gets rank 0's closure with the request (value and model offset) and rebuilds it;
  // it closes the design itself only when none came. The evaluator sees the design it was sent.
  study::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.closure_panels = 16;
  const study::ResolvedObjectives resolved = study::resolve_objectives(s);
  std::vector<double> cells;
  const study::DesignEvaluator evaluator = [&cells](const porosity::ClosureResult& c, const evaluate::Fidelity& f) {
    cells.push_back(c.design.lattice.cell_mm);
    return stand_in(c.design, f, nullptr);
  };
  study::EvaluationRequest request;
  request.x = {1.2, 2.0, 0.9};
  const search::Outcome closed_here = study::serve_request(s, resolved, evaluator, request);
  ASSERT_TRUE(closed_here.ok) << closed_here.reason;
  ASSERT_EQ(cells.size(), 1u);
  // The same request with the closure that closing gives: the same outcome, bit for bit.
  const study::Candidate c = study::solve_candidate(study::apply_variables(s, request.x),
                                                    study::candidate_closure_options(s));
  ASSERT_TRUE(c.ok());
  request.closure_value = c.closure->value;
  request.closure_model_offset = c.closure->design.closure.model_offset;
  const search::Outcome rebuilt = study::serve_request(s, resolved, evaluator, request);
  EXPECT_EQ(rebuilt.objectives, closed_here.objectives);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[1], cells[0]);
  // A value that closing would not give is evaluated as sent: nothing was solved again.
  request.closure_value = c.closure->value * 1.01;
  (void)study::serve_request(s, resolved, evaluator, request);
  ASSERT_EQ(cells.size(), 3u);
  EXPECT_EQ(cells[2], c.closure->value * 1.01);
}
