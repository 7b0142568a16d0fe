#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "io/csv.hpp"
#include "io/design_io.hpp"
#include "io/run_folder.hpp"
#include "io/study_io.hpp"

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
}  // namespace

TEST(StudyIo, ProvidedStudiesLoad) {
  const io::Study axial = io::load_study((kStudies / "femur_axial.toml").string());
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

  const io::Study combined = io::load_study((kStudies / "femur_axial_radial.toml").string());
  EXPECT_EQ(combined.base.profile.family, geometry::ProfileFamily::kAxialRadial);
  EXPECT_EQ(combined.references.size(), 6u);
  EXPECT_EQ(combined.pareto.method, search::Scalarisation2::kEpsilonConstraint);
  EXPECT_DOUBLE_EQ(combined.base.closure.target_porosity, 0.45);
  EXPECT_EQ(combined.pareto.initial_samples, 7);  // default 2 * variables + 1
  EXPECT_EQ(combined.pareto.seed, combined.search.seed);
}

TEST(StudyIo, InitialSamplesKeyIsStrict) {
  const auto with = [](const std::string& line) { return axial_with("[pareto]", "[pareto]\n" + line); };
  EXPECT_EQ(io::parse_study(with("initial_samples = 4"), "s.toml", kStudies).pareto.initial_samples, 4);
  EXPECT_EQ(io::parse_study(with("initial_samples = 0"), "s.toml", kStudies).pareto.initial_samples, 0);
  EXPECT_NE(error_of(with("initial_samples = -1")).find("initial_samples"), std::string::npos);
  EXPECT_NE(error_of(with("initial_samples = 20000")).find("initial_samples"), std::string::npos);
  EXPECT_NE(error_of(with("initial_samples = 2.5")).find("initial_samples"), std::string::npos);
}

TEST(StudyIo, VariablesMapOntoTheDesign) {
  const io::Study s = io::load_study((kStudies / "femur_axial.toml").string());
  const std::vector<double> x = {2.1, 0.7, 1.5};
  const geometry::Design d = io::apply_variables(s, x);
  EXPECT_EQ(d.profile.axial.start, 2.1);
  EXPECT_EQ(d.profile.axial.end, 0.7);
  EXPECT_EQ(d.profile.axial.exponent, 1.5);
  EXPECT_EQ(io::variable_values(s, d), x);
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

TEST(StudyIo, ParetoRunWritesOutputsAndResumesFromCache) {
  io::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.resize(2);  // keep the test short
  s.closure_panels = 16;
  s.pareto.anchor_search.max_evaluations = 8;
  s.pareto.sweep_search.max_evaluations = 8;
  io::StudyFidelity full;  // multi-fidelity: the front again at 150 days
  full.fidelity.horizon_days = 150;
  full.fidelity.fe_element_mm = 0.5;
  s.final_fidelity = full;
  std::atomic<long> calls{0};
  const io::DesignEvaluator evaluator = [&calls](const geometry::Design& d,
                                                 const evaluate::Fidelity& f) {
    return stand_in(d, f, &calls);
  };
  const fs::path out = fs::path(FGS_BINARY_DIR) / "test-study-io" / "run";
  fs::remove_all(out);  // only this test's folder: ctest -j runs the sibling tests at the same time
  io::StudyRunOptions o;
  o.out_dir = out;
  o.threads = 2;
  const io::StudyRunResult first = io::run_study(s, evaluator, o);
  EXPECT_NE(first.status, core::SolveStatus::kInfeasible);
  EXPECT_GE(first.front_size, 6u);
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
  EXPECT_EQ(rows.size(), first.front_size + 1);
  const auto history = io::parse_csv(io::read_file(out / "history.csv"));
  EXPECT_GT(history.size(), rows.size());
  const std::string pareto_first = io::read_file(out / "pareto.csv");

  const long fresh = calls.load();
  const io::StudyRunResult second = io::run_study(s, evaluator, o);
  EXPECT_EQ(calls.load(), fresh);  // everything came from the cache
  EXPECT_EQ(second.evaluations, 0);
  EXPECT_EQ(io::read_file(out / "pareto.csv"), pareto_first);
  EXPECT_EQ(second.hypervolume, first.hypervolume);
}

TEST(StudyIo, SingleObjectiveSearchRespectsConstraint) {
  io::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
  s.references.clear();
  s.final_fidelity.reset();
  s.closure_panels = 16;
  s.objectives = {"ingrowth"};
  s.constraints = {{"peak_von_mises", 150.0, std::nullopt}};
  s.search.max_evaluations = 40;
  const fs::path out = fs::path(FGS_BINARY_DIR) / "test-study-io" / "search";
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  io::StudyRunOptions o;
  o.out_dir = out;
  o.pareto = false;
  o.subcommand = "search";
  const io::StudyRunResult r = io::run_study(
      s, [](const geometry::Design& d, const evaluate::Fidelity& f) { return stand_in(d, f, nullptr); },
      o);
  ASSERT_NE(r.status, core::SolveStatus::kInfeasible) << r.message;
  const auto rows = io::parse_csv(io::read_file(out / "best.csv"));
  ASSERT_EQ(rows.size(), 2u);
  // Columns: member, 3 variables, closure value, ingrowth.
  const double a = std::stod(rows[1][1]), b = std::stod(rows[1][2]), f = std::stod(rows[1][3]);
  EXPECT_LE(40 + 25 * (a + b) * f * f, 150.0 * (1 + 1e-5));
  EXPECT_TRUE(fs::exists(out / "designs/best_00.toml"));
}

TEST(StudyIo, SameFrontWhateverTheThreadCountAndAfterAnInterruption) {
  io::Study s = io::load_study((kStudies / "femur_axial_radial.toml").string());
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
    io::StudyRunOptions o;
    o.out_dir = root / name;
    o.threads = threads;
    return io::run_study(
        s,
        [&calls, interrupt_after](const geometry::Design& d, const evaluate::Fidelity& f) {
          if (interrupt_after >= 0 && calls.load() >= interrupt_after)
            throw std::runtime_error("interrupted");
          return stand_in(d, f, &calls);
        },
        o);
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
