#include "io/run_folder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/fault.hpp"

namespace fs = std::filesystem;

namespace fgs::io {

namespace {

std::string cause(int err) { return std::strerror(err); }

fs::path parent_of(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

/// `p` without trailing separators ("out/run/" names the folder "run" in "out").
fs::path without_trailing_slash(fs::path p) {
  while (p.has_parent_path() && p.filename().empty() && p != p.root_path()) p = p.parent_path();
  return p;
}

/// Write `bytes` to a new file `p`; 0 on success, else the errno of the failure (the file is then
/// removed). `fault` names the fault point passed half-way (core/fault.hpp).
int write_whole(const fs::path& p, const std::string& bytes, bool sync, const char* fault) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  int err = 0;
  std::size_t done = 0;
  const std::size_t half = bytes.size() / 2;
  bool passed_fault = false;
  while (done < bytes.size() && !err) {
    if (!passed_fault && done >= half) {
      passed_fault = true;
      if (core::fault_point(fault)) {
        err = ENOSPC;
        break;
      }
    }
    // Up to the half-way mark first, so the fault point sees a partly written file.
    const std::size_t want = std::min<std::size_t>(done < half ? half - done : bytes.size() - done, 1 << 24);
    const ssize_t n = ::write(fd, bytes.data() + done, want);
    if (n < 0) {
      if (errno != EINTR) err = errno;
    } else {
      done += std::size_t(n);
    }
  }
  if (!passed_fault && !err && core::fault_point(fault)) err = ENOSPC;  // empty file
  if (!err && sync && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && !err) err = errno;  // delayed write errors (quota, NFS) show here
  if (err) ::unlink(p.c_str());
  return err;
}

bool process_gone(long pid) { return pid > 0 && pid != ::getpid() && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH; }

/// The process id after `prefix` in `name` (all digits), or 0.
long pid_suffix(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return 0;
  long pid = 0;
  for (std::size_t i = prefix.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || pid > 1e9) return 0;
    pid = pid * 10 + (name[i] - '0');
  }
  return pid;
}

/// Remove the entries of `dir` named `prefix<pid>` whose process no longer runs (left by a kill).
void remove_leftovers(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (process_gone(pid_suffix(name, prefix))) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

/// Empty when `dir` may be replaced by a run folder, else why not.
std::string not_replaceable(const fs::path& dir) {
  std::error_code ec;
  const auto st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return "";
  if (!fs::is_directory(st)) return "exists and is not a folder (a run folder never replaces a file)";
  if (!fs::is_empty(dir, ec) && !fs::exists(dir / "manifest.json", ec))
    return "is a folder with files but no manifest.json (not an fgscaffold run folder; it is never "
           "replaced): choose a new or empty folder";
  return "";
}

void sync_folder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_file_atomic(const fs::path& path, const std::string& bytes) {
  const fs::path dir = parent_of(path);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the folder " + dir.string() + ": " + ec.message());
  remove_leftovers(dir, path.filename().string() + ".tmp.");
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  if (const int err = write_whole(tmp, bytes, true, "file.partial"))
    throw std::runtime_error("cannot write " + path.string() + ": " + cause(err));
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path.string() + ": " + cause(err));
  }
  sync_folder(dir);  // the rename itself survives a power loss
}

std::string read_file(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw core::InputError(path.string(), "", "", errno == ENOENT ? "file not found" : "cannot be read: " + cause(errno));
  if (S_ISDIR(st.st_mode)) throw core::InputError(path.string(), "", "", "is a folder, not a file");
  if (!S_ISREG(st.st_mode)) throw core::InputError(path.string(), "", "", "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path.string(), "", "", "cannot be opened for reading: " + cause(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw core::InputError(path.string(), "", "", "cannot be read: " + cause(errno));
  return ss.str();
}

// ---------------------------------------------------------------- RunLock

RunLock::RunLock(const fs::path& given, const std::string& option, Claim claim) {
  const fs::path final_dir = without_trailing_slash(given);
  const std::string shown = given.string();
  if (claim == Claim::kRunFolder)
    if (const std::string why = not_replaceable(final_dir); !why.empty())
      throw core::InputError("", option, shown, why);
  const fs::path dir = parent_of(final_dir);
  std::error_code ec;
  for (fs::path p = dir; !p.empty() && !fs::exists(fs::symlink_status(p, ec)); p = p.parent_path()) {
    created_.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) {
    created_.clear();
    throw core::InputError("", option, shown, "its folder " + dir.string() + " cannot be created: " + ec.message());
  }
  lock_path_ = dir / ("." + final_dir.filename().string() + ".lock");
  try {
    acquire(option, shown, dir);
  } catch (...) {
    for (const auto& p : created_) ::rmdir(p.c_str());
    throw;
  }
}

void RunLock::acquire(const std::string& option, const std::string& shown, const fs::path& dir) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw core::InputError("", option, shown, "its folder " + dir.string() + " is not writable: " + cause(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      created_.clear();  // the other process uses them
      char holder[32] = {};
      [[maybe_unused]] const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
      ::close(fd_);
      fd_ = -1;
      if (err == EWOULDBLOCK)
        throw std::runtime_error(shown + " is in use by another fgscaffold process" +
                                 (holder[0] ? std::string(" (pid ") + holder + ")" : std::string()) +
                                 ": wait for it to finish, or choose another " + option);
      throw std::runtime_error("cannot lock " + lock_path_.string() + ": " + cause(err));
    }
    // The holder before us removes the file when it is done: if that happened between our open and
    // our flock, we hold a lock on a removed file and must take the new one.
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  if (fd_ < 0) throw std::runtime_error("cannot lock " + lock_path_.string());
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(fd_, pid.data(), pid.size(), 0);
  }
}

RunLock::~RunLock() {
  if (fd_ >= 0) {
    // Removed while still held: a process that opened it meanwhile sees a removed file and retries.
    ::unlink(lock_path_.c_str());
    ::close(fd_);
  }
  for (const auto& p : created_) ::rmdir(p.c_str());  // deepest first; fails (harmlessly) unless empty
}

// ---------------------------------------------------------------- RunFolder

RunFolder::RunFolder(fs::path final_dir)
    : final_(without_trailing_slash(std::move(final_dir))), start_(std::chrono::steady_clock::now()) {
  if (const std::string why = not_replaceable(final_); !why.empty())
    throw core::InputError(final_.string(), "", "", why);
  const fs::path parent = parent_of(final_);
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + parent.string() + ": " + ec.message());
  const std::string prefix = "." + final_.filename().string() + ".partial.";
  remove_leftovers(parent, prefix);
  remove_leftovers(parent, "." + final_.filename().string() + ".old.");
  staging_ = parent / (prefix + std::to_string(::getpid()));
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error("cannot create a folder in " + parent.string() + ": " + ec.message());
}

RunFolder::~RunFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path RunFolder::path(const std::string& relative) const {
  // Every file of a run stays inside its folder, whatever the names made from the inputs.
  const fs::path rel(relative);
  if (rel.empty() || rel.is_absolute() ||
      std::any_of(rel.begin(), rel.end(), [](const fs::path& part) { return part == ".."; }))
    throw std::invalid_argument("run folder file name outside the run folder: " + relative);
  fs::path p = staging_ / relative;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec)
    throw std::runtime_error("cannot write " + (final_ / relative).parent_path().string() + ": " + ec.message() +
                             " (nothing of this run was kept)");
  return p;
}

void RunFolder::write(const std::string& relative, const std::string& bytes) const {
  if (const int err = write_whole(path(relative), bytes, false, "run.write"))
    throw std::runtime_error("cannot write " + (final_ / relative).string() + ": " + cause(err) +
                             " (nothing of this run was kept)");
}

void RunFolder::write_json(const std::string& relative, const nlohmann::json& value) const {
  write(relative, value.dump(2) + "\n");
}

double RunFolder::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunFolder::write_manifest(const std::string& subcommand, const nlohmann::json& inputs,
                               const nlohmann::json& extra) const {
  nlohmann::json m;
  m["tool"] = "fgscaffold";
  m["version"] = FGS_VERSION;
  m["subcommand"] = subcommand;
  m["inputs"] = inputs;
  m["units"] = {{"length", "mm"}, {"force", "N"}, {"stress", "MPa"}, {"time", "s"},
                {"biological_time", "day"}};
  m["wall_time_s"] = elapsed_s();
  for (auto& [k, v] : extra.items()) m[k] = v;
  write_json("manifest.json", m);
}

void RunFolder::commit() {
  if (committed_) return;
  core::fault_point("run.staged");
  if (const std::string why = not_replaceable(final_); !why.empty())
    throw core::InputError(final_.string(), "", "", why);
  // One step: the new folder takes the old one's place, the old one lands in the staging name.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;
    core::fault_point("run.swapped");
    std::error_code ec;
    fs::remove_all(staging_, ec);
    return;
  }
  const int err = errno;
  if (err == ENOENT) {  // no previous run folder
    if (::rename(staging_.c_str(), final_.c_str()) != 0)
      throw std::runtime_error("cannot move the finished run to " + final_.string() + ": " + cause(errno));
    committed_ = true;
    return;
  }
  if (err != EINVAL && err != ENOSYS && err != ENOTSUP)
    throw std::runtime_error("cannot move the finished run to " + final_.string() + ": " + cause(err));
  // A file system without the exchange: move the old folder aside first (a kill in between leaves
  // it under the hidden name, removed by the next run).
  fs::path old = parent_of(final_) / ("." + final_.filename().string() + ".old." + std::to_string(::getpid()));
  if (::rename(final_.c_str(), old.c_str()) != 0)
    throw std::runtime_error("cannot replace " + final_.string() + ": " + cause(errno));
  if (::rename(staging_.c_str(), final_.c_str()) != 0) {
    const int e = errno;
    ::rename(old.c_str(), final_.c_str());
    throw std::runtime_error("cannot move the finished run to " + final_.string() + ": " + cause(e));
  }
  committed_ = true;
  std::error_code ec;
  fs::remove_all(old, ec);
}

}  // namespace fgs::io
