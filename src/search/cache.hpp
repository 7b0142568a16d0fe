#pragma once
/// Evaluation caches keyed by a caller-given string (e.g. solved design + fidelity + seed), so a search
/// that is run again, or resumed after an interruption, re-evaluates nothing it has already evaluated.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "search/problem.hpp"

namespace fgs::search {

/// Interface the drivers use. Implementations must be thread-safe.
class EvaluationCache {
 public:
  virtual ~EvaluationCache() = default;
  /// The stored outcome for `key`, if any.
  virtual std::optional<Outcome> find(const std::string& key) const = 0;
  /// Store (or replace) the outcome for `key`.
  virtual void store(const std::string& key, const Outcome& outcome) = 0;
  /// Number of distinct keys held.
  virtual std::size_t size() const = 0;
};

/// In-memory cache (lost when the process ends).
class MemoryCache : public EvaluationCache {
 public:
  std::optional<Outcome> find(const std::string& key) const override;
  void store(const std::string& key, const Outcome& outcome) override;
  std::size_t size() const override;
  /// Number of keys for which `predicate` is true.
  std::size_t count_keys(const std::function<bool(const std::string&)>& predicate) const;

 protected:
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Outcome> map_;
};

/// Append-only file cache: one line per evaluation, written and flushed as soon as it is stored; a
/// record counts only once its closing newline is on disk, so an interrupted write (a partial last
/// line) is never trusted: the constructor loads the whole records and cuts a torn last one off the
/// file. One process at a time may open a cache file (the command line holds its lock).
/// Line format (tab-separated, text escaped): `fgs-cache-1 key ok time_s nf f.. ng g.. reason`.
class FileCache : public MemoryCache {
 public:
  /// Open (creating if missing) the cache file at `path` and load its complete records.
  explicit FileCache(std::filesystem::path path);
  void store(const std::string& key, const Outcome& outcome) override;
  /// Records loaded from the file when it was opened.
  std::size_t loaded() const { return loaded_; }
  /// Lines that were ignored on load (partial or malformed).
  std::size_t discarded() const { return discarded_; }
  /// False if the file could not be opened for appending (stores are then kept in memory only).
  bool writable() const { return out_.good(); }
  const std::filesystem::path& path() const { return path_; }
  /// Flush, and hold the cache's lock until the process ends: once this returns no record is being
  /// written, and none will be (for a process about to exit on a stop request).
  void seal();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::size_t loaded_ = 0, discarded_ = 0;
};

/// One cache line for `key` and `outcome` (ends in '\n'); exposed for tests.
std::string format_cache_line(const std::string& key, const Outcome& outcome);
/// Parse one line (without its '\n'); nullopt if malformed.
std::optional<std::pair<std::string, Outcome>> parse_cache_line(const std::string& line);

}  // namespace fgs::search
