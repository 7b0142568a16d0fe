#include "core/error.hpp"

namespace fgs::core {

namespace {
/// `text` on one line and of bounded length: control characters escaped (a TOML string or quoted
/// key may hold a newline), anything past `max` characters cut.
std::string one_line(const std::string& text, std::size_t max = 240) {
  std::string out;
  for (unsigned char c : text) {
    if (out.size() >= max) return out + "...";
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else out += char(c);
  }
  return out;
}

std::string compose(const std::string& file, const std::string& key, const std::string& value,
                    const std::string& rule) {
  std::string msg = file.empty() ? std::string("command line") : one_line(file, 1000);
  if (!key.empty()) msg += (file.empty() ? ": option '" : ": key '") + one_line(key) + "'";
  if (!value.empty()) msg += " = " + one_line(value);
  msg += ": " + one_line(rule, 2000);
  return msg;
}
}  // namespace

InputError::InputError(std::string file, std::string key, std::string value, std::string rule)
    : std::runtime_error(compose(file, key, value, rule)),
      file_(std::move(file)),
      key_(std::move(key)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

Interrupted::Interrupted(const std::string& where) : std::runtime_error("interrupted at " + where) {}

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kNotConverged: return "not_converged";
    case SolveStatus::kInfeasible: return "infeasible";
  }
  return "unknown";
}

}  // namespace fgs::core
