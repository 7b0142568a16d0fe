#pragma once
/// Run folders written atomically: every file goes to a hidden staging folder beside the target, and
/// commit() renames it into place, so an interrupted or failed run leaves no half-written results.
#include <chrono>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace fgs::io {

/// Write a whole file through a temporary name and rename (atomic on POSIX within one file system).
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes);
/// Read a whole file; throws InputError if missing.
std::string read_file(const std::filesystem::path& path);

class RunFolder {
 public:
  /// Stage a run whose final location is `final_dir` (created on commit, replacing an old one).
  explicit RunFolder(std::filesystem::path final_dir);
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;
  /// Removes the staging folder if commit() was never called.
  ~RunFolder();

  /// Path of `relative` inside the staging folder (parent folders are created).
  std::filesystem::path path(const std::string& relative) const;
  void write(const std::string& relative, const std::string& bytes) const;
  void write_json(const std::string& relative, const nlohmann::json& value) const;
  /// Write manifest.json: tool version, subcommand, resolved inputs, seed, timings, units.
  void write_manifest(const std::string& subcommand, const nlohmann::json& inputs,
                      const nlohmann::json& extra = nlohmann::json::object()) const;
  /// Move the staged folder to its final place. Call once, after every file is written.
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
