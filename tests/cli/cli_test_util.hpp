#pragma once
// Helpers of the end-to-end tests: run the fgscaffold executable (synchronously or as a child process
// to signal), read files, and the tiny inputs the evaluate tests run on.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace fgs::test {

namespace fs = std::filesystem;

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

/// This test's own folder under the build tree (ctest -j runs tests as concurrent processes).
inline fs::path test_dir(const std::string& suite) {
  const fs::path p = fs::path(FGS_BINARY_DIR) / suite / ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(p);
  return p;
}

/// `text` with `from` (which must occur once) replaced by `to`.
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

struct Result {
  int exit_code = -1;  ///< exit status, or -1 when ended by a signal
  int signal = 0;      ///< the signal that ended it, or 0
  std::string err;     ///< stderr
};

inline Result decode_status(int status, const fs::path& err_file) {
  Result r;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.err = read_text(err_file);
  return r;
}

/// A running fgscaffold: `args` split on spaces (no quoting needed in these tests), extra environment
/// variables `env`, stdout discarded, stderr to `err_file`.
class Child {
 public:
  Child(const std::string& args, const fs::path& err_file, const std::map<std::string, std::string>& env = {})
      : err_file_(err_file) {
    std::vector<std::string> words{FGS_EXE};
    std::istringstream s(args);
    for (std::string w; s >> w;) words.push_back(w);
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    std::vector<std::string> env_text;
    for (char** e = environ; *e; ++e) {
      const std::string kv = *e;
      if (!env.count(kv.substr(0, kv.find('=')))) env_text.push_back(kv);
    }
    for (const auto& [k, v] : env) env_text.push_back(k + "=" + v);
    std::vector<char*> envp;
    for (auto& e : env_text) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, FGS_EXE, &actions, nullptr, argv.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  pid_t pid() const { return pid_; }
  bool running() {
    if (done_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      result_ = decode_status(status, err_file_);
    }
    return !done_;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  Result wait() {
    if (!done_) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
      done_ = true;
      result_ = decode_status(status, err_file_);
    }
    return result_;
  }

 private:
  fs::path err_file_;
  pid_t pid_ = -1;
  bool done_ = false;
  Result result_;
};

/// Run fgscaffold to the end.
inline Result run_exe(const std::string& args, const fs::path& err_file, const std::map<std::string, std::string>& env = {}) {
  return Child(args, err_file, env).wait();
}

/// Wait (bounded) until `p` exists or the child ends; true if it exists.
inline bool wait_for_file(const fs::path& p, Child& child, double seconds = 300) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(p)) {
    if (!child.running()) return fs::exists(p);
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// A small design (12 x 10 mm) that closes in a fraction of a second.
inline const char* small_design() {
  return R"(schema_version = 1
name = "small"

[envelope]
diameter_mm = 12.0
height_mm = 10.0

[lattice]
type = "cubic_square"
grading = "strut"
cell_mm = 2.0

[profile]
family = "axial"

[profile.axial]
mode = "symmetric"
shape = "cosine"
pore_start_mm = 0.7
pore_end_mm = 1.3

[closure]
variable = "cell_size"
)";
}

/// The shipped defect shrunk around the small design, on a 0.2 mm lattice: 10 mm bone segments of a
/// 14 mm bone, a 10 mm gap, a short plate with two thin screws a side (2.3 M sites, ~18 k elements
/// at 1 mm).
inline std::string tiny_defect() {
  std::string t = read_text(fs::path(FGS_SOURCE_DIR) / "designs/defects/ovine_femur_30mm.toml");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"outer_diameter_mm = 21.0", "outer_diameter_mm = 14.0"},
           {"inner_diameter_mm = 15.0", "inner_diameter_mm = 10.0"},
           {"distal_segment_mm = 20.0", "distal_segment_mm = 10.0"},
           {"proximal_segment_mm = 20.0", "proximal_segment_mm = 10.0"},
           {"[defect]\nlength_mm = 30.0", "[defect]\nlength_mm = 10.0"},
           {"diameter_mm = 21.0   #", "diameter_mm = 12.0   #"},
           {"height_mm = 30.0", "height_mm = 10.0"},
           {"overlap_mm = 5.0", "overlap_mm = 3.0"},
           {"width_mm = 12.0", "width_mm = 8.0"},
           {"thickness_mm = 4.0", "thickness_mm = 3.0"},
           {"length_mm = 60.0", "length_mm = 28.0"},
           {"diameter_mm = 3.5", "diameter_mm = 2.0"},
           {"positions_mm = [4.0, 11.0]", "positions_mm = [3.0, 7.0]"},
           {"lattice_mm = 0.1 ", "lattice_mm = 0.2 "}})
    t = replaced(t, from, to);
  return t;
}

/// `evaluation.json` without its timings (the only part that differs between identical runs).
inline std::string evaluation_without_timings(const fs::path& run) {
  std::string text = read_text(run / "evaluation.json");
  const auto at = text.find("\"timing_s\"");
  if (at == std::string::npos) return text;
  const auto end = text.find('}', at);
  return text.substr(0, at) + text.substr(end + 1);
}

/// Entries of `dir` whose name starts with `prefix` (e.g. hidden staging folders).
inline std::vector<std::string> entries_starting(const fs::path& dir, const std::string& prefix) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) out.push_back(e.path().filename().string());
  return out;
}

/// Serialise a block across the test processes of one build (ctest -j): the first caller builds a
/// shared result, the others wait for it.
class BuildLock {
 public:
  explicit BuildLock(const fs::path& file) {
    fs::create_directories(file.parent_path());
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd_ >= 0) ::flock(fd_, LOCK_EX);
  }
  ~BuildLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

}  // namespace fgs::test
