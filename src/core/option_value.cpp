#include "core/option_value.hpp"

#include <charconv>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"

namespace fgs::core {

namespace {
std::string range_text(double min, double max, bool min_exclusive) {
  return std::string(min_exclusive ? "(" : "[") + format_number(min) + ", " + format_number(max) + "]";
}
}  // namespace

std::int64_t parse_integer_option(const std::string& option, const std::string& text, std::int64_t min,
                                  std::int64_t max) {
  const std::string rule = "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  // from_chars takes no '+'; a leading '+' is still a plain integer.
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (text.empty() || ec == std::errc::invalid_argument || end != last)
    throw InputError("", option, text.empty() ? "\"\"" : text, rule);
  if (ec == std::errc::result_out_of_range || value < min || value > max)
    throw InputError("", option, text, rule);
  return value;
}

double parse_number_option(const std::string& option, const std::string& text, double min, double max,
                           bool min_exclusive) {
  const std::string rule = "must be a number in " + range_text(min, max, min_exclusive);
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  double value = 0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (text.empty() || ec == std::errc::invalid_argument || end != last)
    throw InputError("", option, text.empty() ? "\"\"" : text, rule);
  const bool above_min = min_exclusive ? value > min : value >= min;
  if (ec == std::errc::result_out_of_range || !std::isfinite(value) || !above_min || !(value <= max))
    throw InputError("", option, text, rule);
  return value;
}

double parse_finite_option(const std::string& option, const std::string& text) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  double value = 0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (text.empty() || ec != std::errc() || end != last || !std::isfinite(value))
    throw InputError("", option, text.empty() ? "\"\"" : text, "must be a finite number");
  return value;
}

void check_choice_option(const std::string& option, const std::string& text,
                         const std::vector<std::string>& choices) {
  std::string list;
  for (const auto& c : choices) {
    if (c == text) return;
    list += (list.empty() ? "" : ", ") + c;
  }
  throw InputError("", option, text.empty() ? "\"\"" : text, "must be one of: " + list);
}

}  // namespace fgs::core
