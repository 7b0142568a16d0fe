#include "search/cache.hpp"

#include "core/fault.hpp"

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace fgs::search {

namespace {
constexpr const char* kTag = "fgs-cache-1";

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\\') out += "\\\\";
    else if (c == '\t') out += "\\t";
    else if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

std::optional<std::string> unescape(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\\') {
      out += text[i];
      continue;
    }
    if (++i >= text.size()) return std::nullopt;
    switch (text[i]) {
      case '\\': out += '\\'; break;
      case 't': out += '\t'; break;
      case 'n': out += '\n'; break;
      case 'r': out += '\r'; break;
      default: return std::nullopt;
    }
  }
  return out;
}

std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::optional<double> parse_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

std::optional<long> parse_count(const std::string& s) {
  if (s.empty() || s.size() > 6) return std::nullopt;
  for (char c : s)
    if (c < '0' || c > '9') return std::nullopt;
  return std::stol(s);
}
}  // namespace

std::optional<Outcome> MemoryCache::find(const std::string& key) const {
  std::lock_guard lock(mutex_);
  auto it = map_.find(key);
  if (it == map_.end()) return std::nullopt;
  return it->second;
}

void MemoryCache::store(const std::string& key, const Outcome& outcome) {
  std::lock_guard lock(mutex_);
  map_[key] = outcome;
}

std::size_t MemoryCache::size() const {
  std::lock_guard lock(mutex_);
  return map_.size();
}

std::size_t MemoryCache::count_keys(const std::function<bool(const std::string&)>& predicate) const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& [key, outcome] : map_) n += predicate(key) ? 1 : 0;
  return n;
}

std::string format_cache_line(const std::string& key, const Outcome& outcome) {
  std::string line = kTag;
  line += '\t' + escape(key);
  line += '\t' + std::string(outcome.ok ? "1" : "0");
  line += '\t' + number(outcome.time_s);
  line += '\t' + std::to_string(outcome.objectives.size());
  for (double f : outcome.objectives) line += '\t' + number(f);
  line += '\t' + std::to_string(outcome.constraints.size());
  for (double g : outcome.constraints) line += '\t' + number(g);
  line += '\t' + escape(outcome.reason);
  line += '\n';
  return line;
}

std::optional<std::pair<std::string, Outcome>> parse_cache_line(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    fields.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) break;
    start = tab + 1;
  }
  std::size_t i = 0;
  auto next = [&]() -> const std::string* { return i < fields.size() ? &fields[i++] : nullptr; };
  const std::string* tag = next();
  if (!tag || *tag != kTag) return std::nullopt;
  const std::string* key_text = next();
  if (!key_text) return std::nullopt;
  auto key = unescape(*key_text);
  const std::string* ok = next();
  if (!key || !ok || (*ok != "0" && *ok != "1")) return std::nullopt;
  Outcome outcome;
  outcome.ok = *ok == "1";
  const std::string* time = next();
  if (!time) return std::nullopt;
  auto t = parse_number(*time);
  if (!t) return std::nullopt;
  outcome.time_s = *t;
  for (auto* target : {&outcome.objectives, &outcome.constraints}) {
    const std::string* count_text = next();
    if (!count_text) return std::nullopt;
    auto count = parse_count(*count_text);
    if (!count) return std::nullopt;
    for (long k = 0; k < *count; ++k) {
      const std::string* value = next();
      if (!value) return std::nullopt;
      auto v = parse_number(*value);
      if (!v) return std::nullopt;
      target->push_back(*v);
    }
  }
  const std::string* reason = next();
  if (!reason || i != fields.size()) return std::nullopt;
  auto r = unescape(*reason);
  if (!r) return std::nullopt;
  outcome.reason = *r;
  return std::make_pair(*key, std::move(outcome));
}

FileCache::FileCache(std::filesystem::path path) : path_(std::move(path)) {
  std::optional<std::size_t> whole_bytes;  // set when the file ends in a torn record
  {
    std::ifstream in(path_, std::ios::binary);
    if (in) {
      std::stringstream buffer;
      buffer << in.rdbuf();
      const std::string text = buffer.str();
      std::size_t start = 0;
      while (start < text.size()) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string::npos) {  // partial last record: an interrupted write
          ++discarded_;
          whole_bytes = start;
          break;
        }
        if (auto parsed = parse_cache_line(text.substr(start, end - start))) {
          map_[parsed->first] = std::move(parsed->second);
          ++loaded_;
        } else {
          ++discarded_;
        }
        start = end + 1;
      }
    }
  }
  if (path_.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path_.parent_path(), ec);
  }
  // Repair: cut the torn record off, so the next record starts on its own line and the journal holds
  // whole records only (the caller holds the journal's lock).
  if (whole_bytes) {
    std::error_code ec;
    std::filesystem::resize_file(path_, *whole_bytes, ec);
    if (ec)
      throw std::runtime_error("cannot repair the torn last record of " + path_.string() + ": " +
                               ec.message());
  }
  out_.open(path_, std::ios::binary | std::ios::app);
}

void FileCache::store(const std::string& key, const Outcome& outcome) {
  const std::string line = format_cache_line(key, outcome);
  std::lock_guard lock(mutex_);
  map_[key] = outcome;
  if (out_) {
    // One write a record; under the journal.torn test fault, in two halves with the fault between
    // (a power loss mid-record: the torn line is dropped on load).
    std::size_t done = 0;
    if (core::fault_armed("journal.torn")) {
      done = line.size() / 2;
      out_.write(line.data(), static_cast<std::streamsize>(done)).flush();
      core::fault_point("journal.torn");
    }
    out_.write(line.data() + done, static_cast<std::streamsize>(line.size() - done)).flush();
    core::fault_point("journal.stored");
  }
}

void FileCache::seal() {
  mutex_.lock();  // never released: the process exits
  if (out_) out_.flush();
}

}  // namespace fgs::search
