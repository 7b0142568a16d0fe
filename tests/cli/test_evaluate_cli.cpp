// End-to-end `fgscaffold evaluate` on a tiny case (the small design in a shrunk defect on a 0.2 mm
// lattice, 2 mm elements, drained elastic stimulus, 24 days): a run stopped by SIGINT or killed at
// deterministic points (core/fault.hpp) resumes to the numbers of an uninterrupted run and never
// leaves a half-written run folder; a full disk is exit 1 with nothing written; a second process on
// the same run folder is refused; 1 and 2 threads give the same bytes.
#include <gtest/gtest.h>

#include "plot/format.hpp"

#include <map>
#include <nlohmann/json.hpp>

#include "io/csv.hpp"

#include "cli_test_util.hpp"

namespace {

using namespace fgs::test;
namespace fs = std::filesystem;

const char* kSuite = "test_evaluate_cli";
constexpr int kDays = 24;
// Ingrowth of the tiny case on day 24 [%], the regression value (see the first test).
constexpr double kTinyIngrowthDay24 = 3.15975;

/// The inputs, written once per build folder.
struct Inputs {
  fs::path design, defect;
};
Inputs inputs() {
  const fs::path dir = fs::path(FGS_BINARY_DIR) / kSuite / "inputs";
  BuildLock lock(dir / ".lock");
  Inputs in{dir / "small.toml", dir / "tiny_defect.toml"};
  if (!fs::exists(in.defect)) {
    write_text(in.design, small_design());
    write_text(dir / "tiny_defect.tmp", tiny_defect());
    fs::rename(dir / "tiny_defect.tmp", in.defect);
  }
  return in;
}

std::string args(const fs::path& out, int threads = 1, const std::string& extra = "", bool quiet = true) {
  const Inputs in = inputs();
  return "evaluate " + in.design.string() + " --defect " + in.defect.string() + " --days " + std::to_string(kDays) +
         " --element-mm 2.0 --stimulus elastic --snapshot-days 12,24 --checkpoint-every 4 --threads " +
         std::to_string(threads) + (quiet ? " --quiet" : "") + " --out " + out.string() + (extra.empty() ? "" : " " + extra);
}

/// The uninterrupted run every test compares with (made once, by whichever test needs it first).
fs::path reference() {
  const fs::path out = fs::path(FGS_BINARY_DIR) / kSuite / "reference" / "run";
  BuildLock lock(out.parent_path() / ".lock");
  // Made again when the executable is newer (a build folder kept across changes of the outputs).
  if (!fs::exists(out / "evaluation.json") ||
      fs::last_write_time(FGS_EXE) > fs::last_write_time(out / "evaluation.json")) {
    const Result r = run_exe(args(out), out.parent_path() / "stderr.txt");
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  return out;
}

/// Same numbers and pictures as the reference run (timings and the manifest aside).
void expect_same_as_reference(const fs::path& run) {
  const fs::path ref = reference();
  ASSERT_TRUE(fs::exists(run / "evaluation.json")) << run;
  EXPECT_EQ(evaluation_without_timings(run), evaluation_without_timings(ref));
  EXPECT_EQ(read_text(run / "timeseries.csv"), read_text(ref / "timeseries.csv"));
  EXPECT_EQ(read_text(run / "regional.csv"), read_text(ref / "regional.csv"));
  for (const char* f : {"tissue_xz_day012.png", "tissue_xz_day024.png", "tissue_yz_day024.png", "ingrowth.svg"})
    EXPECT_EQ(read_text(run / f), read_text(ref / f)) << f;
}

/// A run folder is either absent or complete; no staging folder remains once a run has ended.
void expect_complete_or_absent(const fs::path& run) {
  if (fs::exists(run)) {
    EXPECT_TRUE(fs::exists(run / "manifest.json"));
    EXPECT_TRUE(fs::exists(run / "evaluation.json"));
  }
}

fs::path checkpoint_of(const fs::path& run) { return run.string() + ".checkpoint"; }

TEST(EvaluateCli, ReferenceRunHasIngrowthAndIsTheSameOnTwoThreads) {
  const fs::path ref = reference();
  const auto ev = nlohmann::json::parse(read_text(ref / "evaluation.json"));
  const double final_ingrowth = ev["ingrowth"].back()["ingrowth_percent_mean"].get<double>();
  // Regression value of this tiny case (drained elastic stimulus, 2 mm elements): a change of the model's numbers shows
  // here first; update it only for an intended change. Non-zero, so the comparisons below are not
  // between empty lattices.
  EXPECT_GT(final_ingrowth, 0.0);
  EXPECT_NEAR(final_ingrowth, kTinyIngrowthDay24, 0.02 * kTinyIngrowthDay24) << final_ingrowth;
  EXPECT_FALSE(fs::exists(checkpoint_of(ref))) << "a finished run removes its checkpoints";
  const fs::path two = test_dir(kSuite) / "run";
  fs::remove_all(two);
  const Result r = run_exe(args(two, 2), test_dir(kSuite) / "stderr.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_as_reference(two);
}

TEST(EvaluateCli, PanelLaysOutTheRunsTissueMapsAndRefusesAFolderThatIsNotARun) {
  const fs::path ref = reference();  // <suite>/reference/run, maps on days 12 and 24
  const fs::path out = test_dir(kSuite) / "panel.png";
  fs::remove(out);
  const std::string base = "panel " + ref.parent_path().string() + " --quiet --out " + out.string();
  const Result r = run_exe(base + " --rows run --days 12,24 --plane yz", test_dir(kSuite) / "stderr.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto panel = fgs::plot::read_png(read_text(out));
  const auto map = fgs::plot::read_png(read_text(ref / "tissue_yz_day024.png"));
  EXPECT_EQ(panel.width, 36 + 2 * (320 + 8) + 8);  // two columns of 320 px cells
  EXPECT_GT(panel.height, 320 * map.height / map.width);
  const Result bad = run_exe(base + " --rows nowhere", test_dir(kSuite) / "stderr.txt");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--rows"), std::string::npos) << bad.err;
}

TEST(EvaluateCli, RegionalIngrowthOfEveryKindAveragesToTheGlobalOneEveryDay) {
  const fs::path ref = reference();
  const auto ts = fgs::io::parse_csv(read_text(ref / "timeseries.csv"));
  const auto reg = fgs::io::parse_csv(read_text(ref / "regional.csv"));
  ASSERT_EQ(ts.size(), kDays + 2u);  // header, days 0..24
  ASSERT_EQ(reg.front(), (std::vector<std::string>{"day", "replicate", "kind", "bin", "lo_mm", "hi_mm", "pore_sites",
                                                   "mature_sites", "ingrowth_percent"}));
  // (day, kind) -> pore sites, pore-weighted ingrowth
  std::map<std::pair<int, std::string>, std::pair<double, double>> sums;
  for (std::size_t r = 1; r < reg.size(); ++r) {
    auto& [pores, weighted] = sums[{std::stoi(reg[r][0]), reg[r][2]}];
    pores += std::stod(reg[r][6]);
    weighted += std::stod(reg[r][6]) * std::stod(reg[r][8]);
  }
  ASSERT_EQ(sums.size(), 5u * (kDays + 1));
  const double final_ingrowth = std::stod(ts.back()[2]);
  EXPECT_GT(final_ingrowth, 1.0);
  for (int day = 0; day <= kDays; ++day)
    for (const char* kind : {"end", "end_distal", "end_proximal", "row", "ring"}) {
      const auto it = sums.find({day, kind});
      ASSERT_NE(it, sums.end()) << day << " " << kind;
      const auto [pores, weighted] = it->second;
      const bool side = std::string(kind).rfind("end_", 0) == 0;  // a side holds only part of the sites
      if (!side) {
        EXPECT_NEAR(weighted / pores, std::stod(ts[day + 1][2]), 1e-9) << day << " " << kind;
      }
    }
  const auto key = [](const char* kind) { return std::pair<int, std::string>{kDays, kind}; };
  const double both = sums[key("end_distal")].second + sums[key("end_proximal")].second;
  EXPECT_NEAR(both / sums[key("end")].first, final_ingrowth, 1e-9);
  // evaluation.json: the bins and the values on days 0, and the last.
  const auto ev = nlohmann::json::parse(read_text(ref / "evaluation.json"));
  const auto& regional = ev["regional"];
  EXPECT_EQ(regional["bins"]["end"].size(), regional["days"].back()["ingrowth_percent"]["end"].size());
  EXPECT_GT(regional["bins"]["ring"].size(), 1u);
  EXPECT_EQ(regional["days"].back()["day"].get<int>(), kDays);
  EXPECT_TRUE(regional["days"].back()["front_depth_mm"].contains("distal"));
}

TEST(EvaluateCli, SigintStopsAtADayWithACheckpointAndTheSameCommandResumes) {
  const fs::path dir = test_dir(kSuite), run = dir / "run";
  fs::remove_all(run);
  fs::remove_all(checkpoint_of(run));
  int stopped_day = 0;
  {
    Child child(args(run), dir / "stderr.txt");
    ASSERT_TRUE(wait_for_file(checkpoint_of(run) / "seed_1.bin", child)) << read_text(dir / "stderr.txt");
    child.signal(SIGINT);
    const Result r = child.wait();
    ASSERT_EQ(r.exit_code, 130) << r.err;  // 128 + SIGINT
    const auto at = r.err.find("interrupted at day ");
    ASSERT_NE(at, std::string::npos) << r.err;
    stopped_day = std::stoi(r.err.substr(at + 19));
    EXPECT_NE(r.err.find("checkpoint written; resume with the same command: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("evaluate " + inputs().design.string()), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(run)) << "no run folder from a stopped run";
  EXPECT_TRUE(entries_starting(dir, ".run.partial").empty());
  EXPECT_TRUE(fs::exists(checkpoint_of(run) / "seed_1.bin"));
  // The same command again (here with progress lines) resumes from that day and ends like the
  // uninterrupted run.
  EXPECT_GE(stopped_day, 4);
  EXPECT_LT(stopped_day, kDays);
  const Result r = run_exe(args(run, 1, "", false), dir / "stderr2.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming from day " + std::to_string(stopped_day) + "\n"), std::string::npos) << r.err;
  expect_same_as_reference(run);
  EXPECT_FALSE(fs::exists(checkpoint_of(run)));
}

TEST(EvaluateCli, SigtermStopsCleanlyAndASecondSignalStopsAtOnce) {
  const fs::path dir = test_dir(kSuite), run = dir / "run";
  fs::remove_all(run);
  fs::remove_all(checkpoint_of(run));
  {
    Child child(args(run), dir / "stderr.txt");
    ASSERT_TRUE(wait_for_file(checkpoint_of(run) / "seed_1.bin", child));
    child.signal(SIGTERM);
    const Result r = child.wait();
    EXPECT_EQ(r.exit_code, 143) << r.err;  // 128 + SIGTERM
    EXPECT_NE(r.err.find("interrupted at day "), std::string::npos) << r.err;
  }
  fs::remove_all(checkpoint_of(run));
  {
    Child child(args(run), dir / "stderr.txt");
    ASSERT_TRUE(wait_for_file(checkpoint_of(run) / "seed_1.bin", child));
    child.signal(SIGINT);
    child.signal(SIGINT);
    const Result r = child.wait();
    // Ended by the second signal itself, or (if the first was handled at a day boundary before the
    // second arrived) the clean stop; never a completed run.
    EXPECT_TRUE(r.signal == SIGINT || r.exit_code == 130) << r.exit_code << " " << r.signal << " " << r.err;
  }
  EXPECT_FALSE(fs::exists(run));
}

/// Kill -9 at a fault point, then the same command again; the rerun resumes from `resume_day` (0:
/// starts over) and ends like the uninterrupted run.
void kill_and_resume(const std::string& fault, int resume_day, bool with_old_run = false) {
  const fs::path dir = test_dir(kSuite), run = dir / "run";
  fs::remove_all(run);
  fs::remove_all(checkpoint_of(run));
  if (with_old_run) fs::copy(reference(), run, fs::copy_options::recursive);
  const Result killed = run_exe(args(run), dir / "stderr.txt", {{"FGS_FAULT", fault}});
  ASSERT_EQ(killed.signal, SIGKILL) << fault << ": " << killed.exit_code << " " << killed.err;
  expect_complete_or_absent(run);
  if (with_old_run) {
    EXPECT_TRUE(fs::exists(run / "evaluation.json")) << "the old run folder survives";
  }
  const Result r = run_exe(args(run, 1, "", false), dir / "stderr2.txt");
  ASSERT_EQ(r.exit_code, 0) << fault << ": " << r.err;
  if (resume_day > 0) {
    EXPECT_NE(r.err.find("resuming from day " + std::to_string(resume_day) + "\n"), std::string::npos) << r.err;
  } else {
    EXPECT_EQ(r.err.find("resuming"), std::string::npos) << r.err;
  }
  expect_same_as_reference(run);
  EXPECT_FALSE(fs::exists(checkpoint_of(run)));
  EXPECT_TRUE(entries_starting(dir, ".run.").empty()) << "leftovers of the killed run are removed";
}

// Checkpoints on days 4, 8, ..., 20 (none on the last day).
TEST(EvaluateCli, KilledAfterTheSecondCheckpointResumes) { kill_and_resume("checkpoint.saved@2", 8); }
TEST(EvaluateCli, KilledWritingTheFirstCheckpointStartsAgain) { kill_and_resume("file.partial@1", 0); }
TEST(EvaluateCli, KilledWritingTheRunFolderResumes) { kill_and_resume("run.write@3", 20); }
TEST(EvaluateCli, KilledBeforeTheCommitResumes) { kill_and_resume("run.staged", 20); }
TEST(EvaluateCli, KilledWhileReplacingAnOldRunKeepsOneWhole) {
  // Killed with its new folder in place but before its checkpoints were removed: the rerun resumes
  // from the last one and writes the same folder again.
  kill_and_resume("run.swapped", 20, true);
}

TEST(EvaluateCli, FullDiskIsExitOneAndWritesNothingThenResumes) {
  const fs::path dir = test_dir(kSuite), run = dir / "run";
  fs::remove_all(run);
  fs::remove_all(checkpoint_of(run));
  // The disk fills while the results are written: exit 1, one line naming the file and the cause.
  Result r = run_exe(args(run), dir / "stderr.txt", {{"FGS_FAULT", "run.write@2:enospc"}});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(run.string() + "/"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(run));
  EXPECT_TRUE(entries_starting(dir, ".run.").empty());
  // The checkpoints written before were kept: the rerun resumes from the last.
  EXPECT_TRUE(fs::exists(checkpoint_of(run) / "seed_1.bin"));
  // A checkpoint that cannot be written stops the run too, and leaves no temporary file.
  fs::remove_all(checkpoint_of(run));
  r = run_exe(args(run), dir / "stderr.txt", {{"FGS_FAULT", "file.partial@1:enospc"}});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("seed_1.bin: No space left on device"), std::string::npos) << r.err;
  EXPECT_TRUE(entries_starting(checkpoint_of(run), "seed_1.bin.tmp").empty());
  EXPECT_FALSE(fs::exists(run));
  // Bad input is exit 2 and leaves the checkpoints alone.
  r = run_exe(args(run, 1, "--days abc"), dir / "stderr.txt");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_exe(args(run), dir / "stderr.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_as_reference(run);
}

TEST(EvaluateCli, ASecondProcessOnTheSameRunFolderIsRefused) {
  const fs::path dir = test_dir(kSuite), run = dir / "run";
  fs::remove_all(run);
  fs::remove_all(checkpoint_of(run));
  Child first(args(run), dir / "stderr.txt");
  ASSERT_TRUE(wait_for_file(checkpoint_of(run) / "seed_1.bin", first));
  const Result second = run_exe(args(run), dir / "stderr2.txt");
  EXPECT_EQ(second.exit_code, 1) << second.err;
  EXPECT_NE(second.err.find("is in use by another fgscaffold process (pid " + std::to_string(first.pid()) + ")"),
            std::string::npos)
      << second.err;
  first.signal(SIGINT);
  EXPECT_EQ(first.wait().exit_code, 130);
  // The lock went with the first process: the rerun resumes and finishes.
  const Result r = run_exe(args(run), dir / "stderr3.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_as_reference(run);
  EXPECT_TRUE(entries_starting(dir, ".run.lock").empty());
}

}  // namespace
