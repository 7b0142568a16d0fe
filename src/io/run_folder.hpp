#pragma once
/// Run folders written atomically: every file goes to a hidden staging folder beside the target, and
/// commit() swaps it into place, so an interrupted or failed run leaves no half-written results.
///
/// Guarantees (docs/reliability.md): a run killed at any moment leaves the previous run folder (or
/// none) in place, never a mixture; a write error (full disk, read-only folder) names the file and
/// the cause and removes the staging folder; staging folders left by killed processes are removed by
/// the next run of the same folder; a RunLock keeps two processes off one run folder.
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace fgs::io {

/// Write a whole file through a temporary name, flush it to disk and rename (atomic on POSIX within
/// one file system). Throws std::runtime_error naming the file and the cause (e.g. "No space left on
/// device"); the temporary file is removed.
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);
/// Read a whole file; throws InputError if it is missing, not a regular file or unreadable.
std::string read_file(const std::filesystem::path& path);

/// Exclusive claim on a run folder for this process: taken before a run reads or writes anything of
/// it (run folder, checkpoints), released by the destructor. Throws core::InputError (option --out)
/// when the path exists and is not a run folder (a file, or a non-empty folder without
/// manifest.json: never replaced), when its parent folder cannot be written, or when another process
/// holds the claim (std::runtime_error; the lock file `.<name>.lock` beside it names that process).
/// Folders it creates for the run folder are removed again if they are still empty at the end.
/// With Claim::kFile the path is any file the run appends to (a study's journal, option --cache): the
/// same lock beside it, without the run-folder checks.
class RunLock {
 public:
  enum class Claim { kRunFolder, kFile };
  explicit RunLock(const std::filesystem::path& final_dir, const std::string& option = "--out",
                   Claim claim = Claim::kRunFolder);
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  ~RunLock();

 private:
  void acquire(const std::string& option, const std::string& shown, const std::filesystem::path& dir);
  std::filesystem::path lock_path_;
  std::vector<std::filesystem::path> created_;  // folders made for it, removed again if left empty
  int fd_ = -1;
};

class RunFolder {
 public:
  /// Stage a run whose final location is `final_dir` (created on commit, replacing an old one).
  /// Staging folders of this run folder left by processes that no longer run are removed first.
  explicit RunFolder(std::filesystem::path final_dir);
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;
  /// Removes the staging folder if commit() was never called.
  ~RunFolder();

  /// Path of `relative` inside the staging folder (parent folders are created).
  std::filesystem::path path(const std::string& relative) const;
  /// Write a file of the run; throws std::runtime_error naming it and the cause on failure.
  void write(const std::string& relative, const std::string& bytes) const;
  void write_json(const std::string& relative, const nlohmann::json& value) const;
  /// Write manifest.json: tool version, subcommand, resolved inputs, seed, timings, units.
  void write_manifest(const std::string& subcommand, const nlohmann::json& inputs,
                      const nlohmann::json& extra = nlohmann::json::object()) const;
  /// Move the staged folder to its final place (an old run folder there is swapped out in one
  /// atomic step, then removed). Call once, after every file is written.
  void commit();

  const std::filesystem::path& final_dir() const { return final_; }
  const std::filesystem::path& staging_dir() const { return staging_; }
  /// Seconds since this run folder was created.
  double elapsed_s() const;

 private:
  std::filesystem::path final_, staging_;
  bool committed_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace fgs::io
