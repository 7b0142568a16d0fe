#include "cli/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli/command.hpp"

namespace fgs::cli {

namespace {
int terminal_columns() {
  winsize w{};
  if (::ioctl(2, TIOCGWINSZ, &w) == 0 && w.ws_col > 20) return w.ws_col;
  return 100;
}
bool stderr_is_terminal() {
  static const bool tty = ::isatty(2);
  return tty;
}
}  // namespace

void progress(const CommonOptions& common, const std::string& line, bool final) {
  if (common.quiet) return;
  if (stderr_is_terminal()) {
    std::cerr << "\r\033[K" << line << (final ? "\n" : "") << std::flush;
  } else {
    std::cerr << line << "\n";
  }
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = std::lround(s);
  if (t < 60) std::snprintf(buf, sizeof buf, "%ld s", t);
  else if (t < 3600) std::snprintf(buf, sizeof buf, "%ld min %02ld s", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld h %02ld min", t / 3600, (t % 3600) / 60);
  return buf;
}

double eta_seconds(double done, double elapsed, double remaining) {
  if (!(done > 0) || !(elapsed >= 0)) return std::nan("");
  return elapsed / done * std::max(remaining, 0.0);
}

Progress::Progress(const CommonOptions& common, std::string prefix, double total, std::string unit,
                   bool at_most)
    : Progress(common.quiet, stderr_is_terminal(), std::move(prefix), total, std::move(unit), at_most) {}

Progress::Progress(bool quiet, bool terminal, std::string prefix, double total, std::string unit,
                   bool at_most)
    : quiet_(quiet), tty_(terminal), prefix_(std::move(prefix)), unit_(std::move(unit)),
      total_(std::max(total, 0.0)), at_most_(at_most), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

std::string Progress::status_locked(bool bar) const {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  // The rate counts only the work done by this run (a resumed run starts part-way).
  const double eta = eta_seconds(done_ - start_done_, elapsed, total_ - done_);
  const double fraction = total_ > 0 ? std::clamp(done_ / total_, 0.0, 1.0) : 0.0;
  char counts[96];
  if (total_ > 0)
    std::snprintf(counts, sizeof counts, "%.0f/%s%.0f %s, %.0f %%", done_, at_most_ ? "<=" : "", total_,
                  unit_.c_str(), 100 * fraction);
  else
    std::snprintf(counts, sizeof counts, "%.0f %s", done_, unit_.c_str());
  std::string numbers = std::string(counts) + ", elapsed " + format_duration(elapsed);
  if (total_ > 0)
    numbers += std::string(", ETA ") + (at_most_ ? "<= " : "") + (std::isfinite(eta) ? format_duration(eta) : "?");
  if (!bar) return prefix_ + (detail_.empty() ? "" : ": " + detail_) + "  [" + numbers + "]";
  std::string s = prefix_;
  if (total_ > 0) {
    const int width = 24, filled = int(std::lround(fraction * width));
    s += " [" + std::string(filled, '#') + std::string(width - filled, '.') + "]";
  }
  s += " " + numbers;
  if (!detail_.empty()) s += " | " + detail_;
  return s;
}

std::string Progress::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_locked(tty_);
}

void Progress::emit_locked(bool line, bool force) {
  if (quiet_ || finished_) return;
  if (!tty_) {
    if (line) std::cerr << status_locked(false) << "\n" << std::flush;
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (!force && bar_shown_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  std::string s = status_locked(true);
  const std::size_t cols = std::size_t(terminal_columns() - 1);
  if (s.size() > cols) s.resize(cols);
  std::cerr << "\r\033[K" << s << std::flush;
  bar_shown_ = true;
}

void Progress::update(double done, const std::string& detail, bool line) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!started_) {
    // The first report fixes the starting point of the rate (work resumed from a checkpoint or a
    // cache does not count as this run's speed).
    started_ = true;
    start_done_ = std::max(0.0, done - 1);
  }
  done_ = done;
  detail_ = detail;
  emit_locked(line, done_ >= total_);
}

void Progress::advance(double n, bool line) {
  std::lock_guard<std::mutex> lock(mutex_);
  started_ = true;
  done_ += n;
  emit_locked(line, done_ >= total_);
}

void Progress::note(const std::string& detail, bool line) {
  std::lock_guard<std::mutex> lock(mutex_);
  detail_ = detail;
  emit_locked(line, false);
}

void Progress::message(const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (quiet_) return;
  if (tty_ && bar_shown_) std::cerr << "\r\033[K";
  std::cerr << text << "\n";
  if (tty_ && bar_shown_) {
    bar_shown_ = false;
    emit_locked(false, true);
  }
  std::cerr << std::flush;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  if (!quiet_ && tty_ && bar_shown_) std::cerr << "\r\033[K" << std::flush;
  bar_shown_ = false;
  finished_ = true;
}

}  // namespace fgs::cli
