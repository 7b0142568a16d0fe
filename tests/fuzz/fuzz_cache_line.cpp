// Fuzz target: one line of the evaluation cache (search::parse_cache_line). A line either is refused
// (nullopt) or parses into a record whose formatted line parses back to the same line.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "search/cache.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  const auto record = fgs::search::parse_cache_line(line);
  if (!record) return 0;
  std::string formatted = fgs::search::format_cache_line(record->first, record->second);
  if (formatted.empty() || formatted.back() != '\n') std::abort();
  formatted.pop_back();
  const auto again = fgs::search::parse_cache_line(formatted);
  if (!again) std::abort();
  std::string twice = fgs::search::format_cache_line(again->first, again->second);
  twice.pop_back();
  if (twice != formatted) std::abort();
  return 0;
}
