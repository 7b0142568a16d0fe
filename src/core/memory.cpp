#include "core/memory.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace fgs::core {

namespace {
/// The number after `key` in a "key: value kB" file (/proc/meminfo, /proc/self/status), in bytes.
std::optional<std::uint64_t> kib_field(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    std::istringstream s(line.substr(key.size()));
    std::uint64_t kib = 0;
    if (s >> kib) return kib * 1024;
  }
  return std::nullopt;
}

std::optional<std::uint64_t> number_in(const char* file) {
  std::ifstream in(file);
  std::uint64_t v = 0;
  if (in >> v) return v;  // "max" (no limit) fails to parse
  return std::nullopt;
}
}  // namespace

std::optional<std::uint64_t> available_memory_bytes() {
  std::optional<std::uint64_t> avail = kib_field("/proc/meminfo", "MemAvailable:");
  // A container's limit is not in /proc/meminfo, which shows the host.
  const auto max = number_in("/sys/fs/cgroup/memory.max");
  const auto current = number_in("/sys/fs/cgroup/memory.current");
  if (max && current) {
    const std::uint64_t room = *max > *current ? *max - *current : 0;
    if (!avail || room < *avail) avail = room;
  }
  return avail;
}

std::uint64_t peak_rss_bytes() { return kib_field("/proc/self/status", "VmHWM:").value_or(0); }

namespace {
double g_limit_bytes = 0;
}
void set_memory_limit_bytes(double bytes) { g_limit_bytes = bytes; }
double memory_limit_bytes() { return g_limit_bytes; }

std::string format_gigabytes(double bytes) {
  char buf[32];
  const double gb = bytes / 1e9;
  if (gb >= 100) std::snprintf(buf, sizeof buf, "%.0f GB", gb);
  else if (gb >= 10) std::snprintf(buf, sizeof buf, "%.1f GB", gb);
  else std::snprintf(buf, sizeof buf, "%.2f GB", gb);
  return buf;
}

}  // namespace fgs::core
