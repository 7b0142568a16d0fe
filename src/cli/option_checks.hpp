#pragma once
/// CLI11 validators that check an option's text before CLI11 converts it, and throw the same
/// core::InputError as a bad file value ("command line: option '--days' = abc: must be an integer in
/// [0, 2000]"): main prints it on one line, exit 2.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/option_value.hpp"
#include "core/violation.hpp"

namespace fgs::cli {

inline CLI::Validator integer_in(const std::string& option, std::int64_t min, std::int64_t max) {
  return CLI::Validator(
      [=](std::string& text) {
        core::parse_integer_option(option, text, min, max);
        return std::string();
      },
      "INT in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
}

inline CLI::Validator number_in(const std::string& option, double min, double max, bool min_exclusive = false) {
  return CLI::Validator(
      [=](std::string& text) {
        core::parse_number_option(option, text, min, max, min_exclusive);
        return std::string();
      },
      "NUMBER");
}

/// A finite number; its rule is checked where its options struct is validated.
inline CLI::Validator finite_number(const std::string& option) {
  return CLI::Validator(
      [=](std::string& text) {
        core::parse_finite_option(option, text);
        return std::string();
      },
      "NUMBER");
}

/// Throws an options struct's violation `v` (if any) as an error of the flag that set the field:
/// `flags` maps member keys to flag names; other keys are shown as they are.
inline void throw_as_flag(const core::Violation& v, const std::map<std::string, std::string>& flags) {
  if (v.ok()) return;
  const auto f = flags.find(v.key);
  throw core::InputError("", f != flags.end() ? f->second : v.key, v.value, v.rule);
}

inline CLI::Validator one_of(const std::string& option, const std::vector<std::string>& choices) {
  std::string names;
  for (const auto& c : choices) names += (names.empty() ? "" : "|") + c;
  return CLI::Validator(
      [=](std::string& text) {
        core::check_choice_option(option, text, choices);
        return std::string();
      },
      names);
}

}  // namespace fgs::cli
