#pragma once
/// Command-line option values checked in one place, so every bad flag gives the same one-line
/// message as a bad file value: core::InputError("", option, text, rule) (main prints it, exit 2).
#include <cstdint>
#include <string>
#include <vector>

namespace fgs::core {

/// `text` as an integer in [min, max]: digits only (an optional sign), no fraction, no exponent,
/// nothing after it. Throws InputError naming `option`.
std::int64_t parse_integer_option(const std::string& option, const std::string& text, std::int64_t min,
                                  std::int64_t max);

/// `text` as a finite number in [min, max] (or (min, max] with min_exclusive). Throws InputError.
double parse_number_option(const std::string& option, const std::string& text, double min, double max,
                           bool min_exclusive = false);

/// `text` as a finite number, for an option whose rule its options struct owns. Throws InputError.
double parse_finite_option(const std::string& option, const std::string& text);

/// `text` must be one of `choices`; throws InputError listing them.
void check_choice_option(const std::string& option, const std::string& text,
                         const std::vector<std::string>& choices);

}  // namespace fgs::core
