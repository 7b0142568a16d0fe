// End-to-end `fgscaffold pareto` on the tiny study of tests/mpi/data (real coupled evaluator, a few
// seconds a run): SIGINT or SIGTERM mid-study seals the journal, says how to resume and writes no run
// folder, and the same command resumes to the front of an uninterrupted run, repeating no
// evaluation; so does kill -9 at fixed points of the journal and of the run folder's commit; a second
// process on the same journal is refused while the first runs.
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <thread>

#include "../support/journal.hpp"
#include "cli_test_util.hpp"

namespace {

using namespace fgs::test;
namespace fs = std::filesystem;

const char* kSuite = "test_study_cli";
const fs::path kStudy = fs::path(FGS_SOURCE_DIR) / "tests" / "mpi" / "data" / "tiny_study.toml";

std::string pareto_args(const fs::path& out, const std::string& extra = "") {
  return "pareto " + kStudy.string() + " --threads 1 --quiet --out " + out.string() +
         (extra.empty() ? "" : " " + extra);
}

/// Complete records of a journal, and whether every key among them is there once.
std::pair<std::size_t, bool> journal_lines(const fs::path& cache) {
  const JournalCount c = count_journal(cache);
  return {c.records, c.unique()};
}

/// Wait (bounded) until the journal holds `records` complete lines or the child ends.
bool wait_for_records(const fs::path& cache, std::size_t records, Child& child) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (journal_lines(cache).first < records) {
    if (!child.running() || std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// The uninterrupted run the others compare with (made once).
fs::path reference() {
  const fs::path out = fs::path(FGS_BINARY_DIR) / kSuite / "reference" / "run";
  BuildLock lock(out.parent_path() / ".lock");
  // Made again when the executable is newer (a build folder kept across changes of the numbers).
  if (!fs::exists(out / "pareto.csv") || fs::last_write_time(FGS_EXE) > fs::last_write_time(out / "pareto.csv")) {
    fs::remove_all(out);
    fs::remove(out.string() + ".cache");
    const Result r = run_exe(pareto_args(out), out.parent_path() / "stderr.txt");
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  return out;
}

void stop_and_resume(int sig) {
  const fs::path dir = test_dir(kSuite), run = dir / "run", cache = run.string() + ".cache";
  fs::remove_all(run);
  fs::remove(cache);
  std::size_t left = 0;
  {
    Child child(pareto_args(run), dir / "stderr.txt");
    ASSERT_TRUE(wait_for_records(cache, 3, child)) << read_text(dir / "stderr.txt");
    child.signal(sig);
    const Result r = child.wait();
    EXPECT_EQ(r.exit_code, 128 + sig) << r.err;
    EXPECT_NE(r.err.find(std::string("pareto stopped by ") + (sig == SIGINT ? "SIGINT" : "SIGTERM")),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("resume with the same command: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("pareto " + kStudy.string()), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(run)) << "no run folder from a stopped study";
  EXPECT_TRUE(entries_starting(dir, ".run.partial").empty());
  // Every record the stopped run left is whole (its last byte a newline) and there once.
  const std::string text = read_text(cache);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const auto [records, unique] = journal_lines(cache);
  left = records;
  EXPECT_GE(left, 3u);
  EXPECT_TRUE(unique);
  // The same command resumes to the uninterrupted front; nothing in the journal is evaluated again.
  const Result r = run_exe(pareto_args(run), dir / "stderr2.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path ref = reference();
  EXPECT_EQ(read_text(run / "pareto.csv"), read_text(ref / "pareto.csv"));
  const auto [after, still_unique] = journal_lines(cache);
  EXPECT_TRUE(still_unique) << "a resumed study evaluated a journal record again";
  EXPECT_EQ(after, journal_lines(ref.string() + ".cache").first);
}

}  // namespace

TEST(StudyCli, SigintSealsTheJournalAndTheSameCommandResumes) { stop_and_resume(SIGINT); }

TEST(StudyCli, SigtermSealsTheJournalAndTheSameCommandResumes) { stop_and_resume(SIGTERM); }

TEST(StudyCli, ASecondStudyOnTheSameJournalIsRefused) {
  const fs::path dir = test_dir(kSuite), cache = dir / "shared.cache";
  fs::remove(cache);
  fs::remove_all(dir / "a");
  fs::remove_all(dir / "b");
  Child first(pareto_args(dir / "a", "--cache " + cache.string()), dir / "stderr_a.txt");
  ASSERT_TRUE(wait_for_records(cache, 1, first)) << read_text(dir / "stderr_a.txt");
  const Result second = run_exe(pareto_args(dir / "b", "--cache " + cache.string()), dir / "stderr_b.txt");
  EXPECT_EQ(second.exit_code, 1) << second.err;
  EXPECT_NE(second.err.find("is in use by another fgscaffold process"), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("--cache"), std::string::npos) << second.err;
  EXPECT_FALSE(fs::exists(dir / "b"));
  EXPECT_EQ(first.wait().exit_code, 0);
  EXPECT_TRUE(journal_lines(cache).second);
}

namespace {

/// Kill -9 at a fault point of the journal or the run folder (FGS_FAULT, deterministic positions),
/// then run the same command again: the front is the uninterrupted run's, every evaluation the killed
/// run completed is kept (`kept` records, 0: not checked) and none is repeated.
void kill_and_resume(const std::string& fault, std::size_t kept) {
  const fs::path dir = test_dir(kSuite), run = dir / "run", cache = run.string() + ".cache";
  fs::remove_all(run);
  fs::remove(cache);
  const Result killed = run_exe(pareto_args(run), dir / "stderr.txt", {{"FGS_FAULT", fault}});
  ASSERT_EQ(killed.signal, SIGKILL) << fault << ": " << killed.exit_code << " " << killed.err;
  EXPECT_FALSE(fs::exists(run / "pareto.csv")) << fault << ": a killed study left a run folder";
  const auto [left, unique] = journal_lines(cache);
  if (kept > 0) {
    EXPECT_EQ(left, kept) << fault;
  }
  EXPECT_TRUE(unique) << fault;
  const Result r = run_exe(pareto_args(run), dir / "stderr2.txt");
  ASSERT_EQ(r.exit_code, 0) << fault << ": " << r.err;
  const fs::path ref = reference();
  EXPECT_EQ(read_text(run / "pareto.csv"), read_text(ref / "pareto.csv")) << fault;
  const auto [after, still_unique] = journal_lines(cache);
  EXPECT_TRUE(still_unique) << fault << ": a resumed study evaluated a journal record again";
  EXPECT_EQ(after, journal_lines(ref.string() + ".cache").first) << fault;
  EXPECT_TRUE(entries_starting(dir, ".run.").empty()) << fault << ": leftovers of the killed run";
}

}  // namespace

TEST(StudyCli, KilledAfterTheFirstRecordResumes) { kill_and_resume("journal.stored@1", 1); }
TEST(StudyCli, KilledMidStudyResumes) { kill_and_resume("journal.stored@5", 5); }
// A record torn by the kill is dropped on load and evaluated again; the two before it are kept.
TEST(StudyCli, KilledWritingARecordDropsOnlyThatRecord) { kill_and_resume("journal.torn@3", 2); }
TEST(StudyCli, KilledCommittingTheRunFolderResumes) { kill_and_resume("run.staged", 0); }
