#pragma once
/// Canonical text of a value's content, for cache keys: "name=value;" fields with doubles written
/// exactly (%.17g), so two inputs have the same fingerprint only if every field is equal. Each module
/// writes the fingerprint of its own input structs (geometry::fingerprint, defect::fingerprint).
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace fgs::core {

class Fingerprint {
 public:
  Fingerprint& add(std::string_view name, double value) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", value);
    return field(name, b);
  }
  Fingerprint& add(std::string_view name, int value) { return field(name, std::to_string(value)); }
  Fingerprint& add(std::string_view name, bool value) { return field(name, value ? "true" : "false"); }
  Fingerprint& add(std::string_view name, const char* value) { return field(name, value); }
  Fingerprint& add(std::string_view name, const std::vector<double>& values) {
    std::string t;
    char b[40];
    for (double v : values) {
      std::snprintf(b, sizeof b, "%.17g,", v);
      t += b;
    }
    return field(name, t);
  }
  const std::string& text() const { return text_; }

 private:
  Fingerprint& field(std::string_view name, std::string_view value) {
    text_.append(name).append("=").append(value).append(";");
    return *this;
  }
  std::string text_;
};

/// 128-bit hash of `text` (two independent 64-bit FNV-1a style streams) as 32 hex digits; stable
/// across machines and builds.
inline std::string stable_hash128(std::string_view text) {
  std::uint64_t a = 1469598103934665603ull, b = 0x9e3779b97f4a7c15ull;
  for (unsigned char ch : text) {
    a = (a ^ ch) * 1099511628211ull;
    b = (b ^ ch) * 0x100000001b3ull + 0x7f4a7c15;
  }
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  return buffer;
}

}  // namespace fgs::core
