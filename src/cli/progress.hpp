#pragma once
/// Progress of long work on stderr: a bar with a percentage and an ETA that redraws in place on a
/// terminal, plain lines with the same numbers otherwise (CI, log files), nothing with --quiet.
#include <chrono>
#include <mutex>
#include <string>

namespace fgs::cli {

struct CommonOptions;

/// "42 s", "3 min 05 s", "1 h 02 min".
std::string format_duration(double seconds);

/// The ETA of `remaining` units when `done` units took `elapsed` seconds (NaN until done > 0).
double eta_seconds(double done, double elapsed, double remaining);

class Progress {
 public:
  /// Work of `total` units named `unit` ("days", "evaluations"), lines prefixed by `prefix`; total 0:
  /// unknown (a count without ETA). `at_most`: `total` is a budget that the work may stop short of
  /// (the ETA is then an upper bound). The clock starts here.
  Progress(const CommonOptions& common, std::string prefix, double total, std::string unit,
           bool at_most = false);
  /// As above with an explicit terminal decision (tests).
  Progress(bool quiet, bool terminal, std::string prefix, double total, std::string unit, bool at_most);

  /// Set the units done and the detail text. On a terminal the bar is redrawn (at most 10 times a
  /// second); otherwise, when `line` is set, one line is printed. Thread-safe.
  void update(double done, const std::string& detail, bool line = true);
  /// Add `n` units done, keeping the detail. Thread-safe.
  void advance(double n = 1, bool line = false);
  /// Replace the detail text only. Thread-safe.
  void note(const std::string& detail, bool line = true);
  /// A line of its own (kept above the bar on a terminal; printed after finish() too). Thread-safe.
  void message(const std::string& text);
  /// Clear the bar; no further output from this object.
  void finish();
  ~Progress();

  /// The text the bar or line shows now (without terminal control codes).
  std::string status() const;

 private:
  std::string status_locked(bool bar) const;
  void emit_locked(bool line, bool force);

  bool quiet_, tty_;
  std::string prefix_, unit_;
  double total_, done_ = 0;
  bool at_most_;
  std::string detail_;
  bool started_ = false, finished_ = false, bar_shown_ = false;
  double start_done_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  mutable std::mutex mutex_;
};

}  // namespace fgs::cli
