#pragma once
/// What this machine and this process have in memory: the figures the up-front memory checks compare
/// their estimates with, and the measured peak they were calibrated against.
#include <cstdint>
#include <optional>
#include <string>

namespace fgs::core {

/// Memory a new allocation can get now: MemAvailable of /proc/meminfo, lowered to the room left
/// under a cgroup (v2) memory.max when one is set. Nothing if neither can be read.
std::optional<std::uint64_t> available_memory_bytes();

/// Peak resident set size of this process so far (VmHWM of /proc/self/status); 0 if unknown.
std::uint64_t peak_rss_bytes();

/// The limit of --max-memory-gb in bytes (0: none), set once by main for the whole run.
void set_memory_limit_bytes(double bytes);
double memory_limit_bytes();

/// "1.23 GB" (10^9 bytes), three significant digits at most.
std::string format_gigabytes(double bytes);

}  // namespace fgs::core
