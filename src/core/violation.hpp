#pragma once
/// The one validation convention of options structs: `validate()` returns the first rule broken as
/// {key, value, rule} (empty when valid); readers and flags add the file or option context and throw
/// core::InputError.
#include <string>

namespace fgs::core {

struct Violation {
  std::string key, value, rule;
  bool ok() const { return key.empty(); }
};

}  // namespace fgs::core
