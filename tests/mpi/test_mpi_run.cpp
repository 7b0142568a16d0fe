// `fgscaffold pareto` under mpirun on localhost, on the tiny study of tests/mpi/data: the farm
// gives the threaded run's front, archive and hypervolume, and a job killed mid-way (a worker or
// rank 0, SIGKILL) resumes from the journal to the same front, losing and repeating no evaluation.
//
// ctest runs each test as its own process; the threaded run (test Baseline) is a fixture the others
// compare with (tests/mpi/CMakeLists.txt).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "../support/journal.hpp"
#include "io/csv.hpp"
#include "io/run_folder.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {
const fs::path kStudy = fs::path(FGS_SOURCE_DIR) / "tests" / "mpi" / "data" / "tiny_study.toml";
const fs::path kRoot = fs::path(FGS_BINARY_DIR) / "test-mpi-run";
const fs::path kBaseline = kRoot / "threaded";

std::string read(const fs::path& p) { return fgs::io::read_file(p); }

/// The command line of `fgscaffold pareto` on the tiny study into `out`, under mpirun with `ranks`
/// ranks (0: no mpirun), each rank with `threads` threads.
std::string pareto_command(const fs::path& out, int ranks, int threads) {
  std::string cmd;
  if (ranks > 0)
    cmd =
        std::string(FGS_MPIEXEC) + " " + FGS_MPIEXEC_FLAGS + " -np " + std::to_string(ranks) + " ";
  return cmd + FGS_EXE + " pareto " + kStudy.string() + " --threads " + std::to_string(threads) +
         " --out " + out.string();
}

int shell(const std::string& cmd, const fs::path& log) {
  const int status = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Complete records of a journal and the distinct keys among them.
std::pair<std::size_t, std::size_t> journal_records(const fs::path& cache) {
  const fgs::test::JournalCount c = fgs::test::count_journal(cache);
  return {c.records, c.keys};
}

/// history.csv without its time_s and cached columns (wall times differ from run to run; a resumed
/// run finds in the journal what the first part of it evaluated).
std::vector<std::vector<std::string>> history_without_times(const fs::path& run) {
  auto rows = fgs::io::parse_csv(read(run / "history.csv"));
  if (rows.empty()) return rows;
  const std::vector<std::string> header = rows[0];
  EXPECT_NE(std::find(header.begin(), header.end(), "ingrowth [%]"), header.end());
  for (auto& row : rows) {
    std::vector<std::string> kept;
    for (std::size_t c = 0; c < row.size() && c < header.size(); ++c)
      if (header[c] != "time_s" && header[c] != "cached") kept.push_back(row[c]);
    row = std::move(kept);
  }
  return rows;
}

/// The value of `"key": value` in summary.json, as text.
std::string summary_value(const fs::path& run, const std::string& key) {
  const std::string text = read(run / "summary.json");
  const auto at = text.find("\"" + key + "\":");
  if (at == std::string::npos) return "";
  const auto begin = at + key.size() + 3;
  return text.substr(begin, text.find_first_of(",\n}", begin) - begin);
}

void expect_same_run(const fs::path& run) {
  EXPECT_EQ(read(run / "pareto.csv"), read(kBaseline / "pareto.csv")) << run;
  EXPECT_EQ(history_without_times(run), history_without_times(kBaseline)) << run;
  for (const char* key : {"hypervolume", "hypervolume_sweep", "front_size"}) {
    EXPECT_FALSE(summary_value(run, key).empty()) << key;
    EXPECT_EQ(summary_value(run, key), summary_value(kBaseline, key)) << key;
  }
}

/// Rank `rank` among the processes that `mpirun` (pid) started, found by OMPI_COMM_WORLD_RANK in
/// their environment; 0 if none (yet).
pid_t rank_pid(pid_t mpirun, int rank) {
  const std::string wanted = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string pid, comm, state;
    long ppid = 0;
    if (!(stat >> pid >> comm >> state >> ppid) || ppid != mpirun) continue;
    std::ifstream environ_file(entry.path() / "environ", std::ios::binary);
    std::string var;
    while (std::getline(environ_file, var, '\0'))
      if (var == wanted) return static_cast<pid_t>(std::stol(name));
  }
  return 0;
}

constexpr int kMpirun = -1;  // kill_and_resume's victim: mpirun itself (as a scheduler signals a job)

/// Start the MPI run into `out`, send `sig` to rank `victim` (or to mpirun) once the journal holds
/// `after` records, wait for the job to end; then run the same command again to the end. Returns
/// the records the killed job left; its log is out + "-killed.log".
std::size_t kill_and_resume(const fs::path& out, int victim, std::size_t after, int sig = SIGKILL) {
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  fs::create_directories(kRoot);
  const std::string cmd =
      "exec " + pareto_command(out, 3, 1) + " > " + out.string() + "-killed.log 2>&1";
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t mpirun = 0;
  EXPECT_EQ(posix_spawn(&mpirun, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ),
            0);
  const fs::path cache = out.string() + ".cache";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  bool killed = false;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(mpirun, &status, WNOHANG) == mpirun) break;  // ended before the kill: a failure
    if (journal_records(cache).first >= after) {
      if (const pid_t pid = victim == kMpirun ? mpirun : rank_pid(mpirun, victim)) {
        kill(pid, sig);
        killed = true;
        waitpid(mpirun, &status, 0);
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(killed) << "the job ended or stalled before rank " << victim << " could be killed";
  if (!killed) {
    kill(mpirun, SIGKILL);
    waitpid(mpirun, &status, 0);
  }
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the killed job reported success";
  EXPECT_FALSE(fs::exists(out / "pareto.csv")) << "a killed run left a run folder";
  const std::size_t left = journal_records(cache).first;
  EXPECT_GE(left, after);

  EXPECT_EQ(shell(pareto_command(out, 3, 1), out.string() + "-resumed.log"), 0)
      << read(out.string() + "-resumed.log");
  return left;
}
}  // namespace

TEST(MpiRun, Baseline) {
  fs::remove_all(kBaseline);
  fs::remove(kBaseline.string() + ".cache");
  fs::create_directories(kRoot);
  const fs::path log = kRoot / "threaded.log";
  ASSERT_EQ(shell(pareto_command(kBaseline, 0, 2), log), 0) << read(log);
  const auto rows = fgs::io::parse_csv(read(kBaseline / "pareto.csv"));
  EXPECT_GE(rows.size(), 3u);  // a front of two members at least: the comparisons mean something
  const auto [records, keys] = journal_records(kBaseline.string() + ".cache");
  EXPECT_GT(records, 8u);
  EXPECT_EQ(records, keys);
}

TEST(MpiRun, ThreeRanksGiveTheThreadedRun) {
  const fs::path out = kRoot / "ranks3";
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  const fs::path log = kRoot / "ranks3.log";
  ASSERT_EQ(shell(pareto_command(out, 3, 1), log), 0) << read(log);
  expect_same_run(out);
  // Every evaluation once in the journal, as many as the threaded run made.
  const auto [records, keys] = journal_records(out.string() + ".cache");
  EXPECT_EQ(records, keys);
  EXPECT_EQ(records, journal_records(kBaseline.string() + ".cache").first);
}

TEST(MpiRun, OneRankIsTheThreadedRun) {
  const fs::path out = kRoot / "ranks1";
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  const fs::path log = kRoot / "ranks1.log";
  ASSERT_EQ(shell(pareto_command(out, 1, 2), log), 0) << read(log);
  expect_same_run(out);
}

TEST(MpiRun, KilledWorkerResumesToTheSameFront) {
  const fs::path out = kRoot / "kill-worker";
  const std::size_t left = kill_and_resume(out, 1, 5);
  expect_same_run(out);
  // Nothing lost, nothing repeated: the journal holds each evaluation once, as many as the
  // uninterrupted run made.
  const auto [records, keys] = journal_records(out.string() + ".cache");
  EXPECT_EQ(records, keys);
  EXPECT_EQ(records, journal_records(kBaseline.string() + ".cache").first);
  const std::string resumed = read(out.string() + "-resumed.log");
  EXPECT_NE(resumed.find("resuming: " + std::to_string(left) + " cached evaluations"),
            std::string::npos)
      << resumed;
}

// A scheduler's SIGTERM goes to mpirun, which passes it to every rank: rank 0 seals the journal and
// says how to resume, the workers end at once (their evaluations in flight dropped), and the same
// command finishes the study with nothing lost or repeated.
TEST(MpiRun, SigtermToTheJobSealsTheJournalAndTheSameCommandResumes) {
  const fs::path out = kRoot / "sigterm-job";
  const std::size_t left = kill_and_resume(out, kMpirun, 5, SIGTERM);
  const std::string log = read(out.string() + "-killed.log");
  EXPECT_NE(log.find("pareto stopped by SIGTERM: every completed evaluation is in the journal"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("stopping at the next clean point"), log.rfind("stopping at the next clean point"))
      << "more than one rank announced the stop:\n" << log;
  expect_same_run(out);
  const auto [records, keys] = journal_records(out.string() + ".cache");
  EXPECT_EQ(records, keys);
  EXPECT_EQ(records, journal_records(kBaseline.string() + ".cache").first);
  EXPECT_NE(read(out.string() + "-resumed.log").find("resuming: " + std::to_string(left) + " cached evaluations"),
            std::string::npos);
}

// A SIGTERM to one worker alone (its node reclaimed) ends that worker at once, and with it the job;
// the journal keeps every completed evaluation.
TEST(MpiRun, SigtermToAWorkerEndsTheJobAndTheSameCommandResumes) {
  const fs::path out = kRoot / "sigterm-worker";
  kill_and_resume(out, 2, 5, SIGTERM);
  const std::string log = read(out.string() + "-killed.log");
  EXPECT_NE(log.find("pareto worker rank 2 stopped by SIGTERM"), std::string::npos) << log;
  expect_same_run(out);
  const auto [records, keys] = journal_records(out.string() + ".cache");
  EXPECT_EQ(records, keys);
  EXPECT_EQ(records, journal_records(kBaseline.string() + ".cache").first);
}

TEST(MpiRun, KilledRankZeroResumesToTheSameFront) {
  const fs::path out = kRoot / "kill-rank0";
  kill_and_resume(out, 0, 8);
  expect_same_run(out);
  const auto [records, keys] = journal_records(out.string() + ".cache");
  EXPECT_EQ(records, keys);
  EXPECT_EQ(records, journal_records(kBaseline.string() + ".cache").first);
}

namespace {
/// `mpirun` with rank 0 on `rank0_study` and two workers on `worker_study` (MPMD), into `out`.
int mpmd(const std::string& rank0_study, const std::string& worker_study, const fs::path& out,
         std::string* err) {
  fs::create_directories(out.parent_path());
  const std::string tail = " --threads 1 --out " + out.string();
  const std::string cmd = std::string(FGS_MPIEXEC) + " " + FGS_MPIEXEC_FLAGS + " -np 1 " + FGS_EXE +
                          " pareto " + rank0_study + tail + " : -np 2 " + FGS_EXE + " pareto " +
                          worker_study + tail;
  const fs::path log = out.string() + ".log";
  const int code = shell(cmd, log);
  *err = read(log);
  return code;
}

/// The tiny study with `from` replaced by `to`, written with its defect and design into `dir`.
fs::path edited_study(const fs::path& dir, const std::string& from, const std::string& to) {
  fs::create_directories(dir);
  for (const char* f : {"tiny_defect.toml", "tiny_base.toml"})
    fs::copy_file(kStudy.parent_path() / f, dir / f, fs::copy_options::overwrite_existing);
  std::string text = read(kStudy);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  std::ofstream(dir / "tiny_study.toml") << text;
  return dir / "tiny_study.toml";
}
}  // namespace

TEST(MpiRun, WorkerWithAnotherStudyStopsTheJob) {
  const fs::path dir = kRoot / "other-study";
  const fs::path other = edited_study(dir, "horizon_days = 30", "horizon_days = 20");
  std::string err;
  EXPECT_EQ(mpmd(kStudy.string(), other.string(), dir / "out", &err), 2) << err;
  EXPECT_NE(err.find("error: MPI rank 1: holds another study"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_FALSE(fs::exists(dir.string() + "/out.cache"));  // nothing evaluated, no journal
}

TEST(MpiRun, WorkerThatCannotReadTheStudyStopsTheJob) {
  const fs::path dir = kRoot / "unreadable-study";
  std::string err;
  EXPECT_EQ(mpmd(kStudy.string(), (dir / "missing.toml").string(), dir / "out", &err), 2) << err;
  EXPECT_NE(err.find("error: MPI rank 1: could not load the study"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(MpiRun, BadStudyOnEveryRankIsOneError) {
  const fs::path dir = kRoot / "bad-study";
  const fs::path bad = edited_study(dir, "name = \"ingrowth\"", "name = \"bone_volume\"");
  std::string err;
  EXPECT_EQ(mpmd(bad.string(), bad.string(), dir / "out", &err), 2) << err;
  // Rank 0's own message, once; the workers stay silent.
  const auto first = err.find("objectives[0].name");
  EXPECT_NE(first, std::string::npos) << err;
  EXPECT_EQ(err.find("objectives[0].name", first + 1), std::string::npos) << err;
  EXPECT_EQ(err.find("MPI rank"), std::string::npos) << err;
}
