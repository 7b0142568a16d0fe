#pragma once
/// The one validation convention of options structs: `validate()` returns the first rule broken as
/// {key, value, rule} (empty when valid); readers and flags add the file or option context and throw
/// core::InputError. Keys are the member names (nested members dotted, "anchor_search.restarts").
#include <string>

#include "core/error.hpp"
#include "core/format.hpp"

namespace fgs::core {

struct Violation {
  std::string key, value, rule;
  bool ok() const { return key.empty(); }
  /// "key = value: rule", for messages without a file.
  std::string text() const { return key + " = " + value + ": " + rule; }
  /// The same violation of a nested member: key "prefix.key".
  Violation nested(const std::string& prefix) const {
    return ok() ? *this : Violation{prefix + "." + key, value, rule};
  }
};

/// A violation of `key` with the number `value` as message text.
inline Violation broken(const std::string& key, double value, std::string rule) {
  return {key, format_number(value), std::move(rule)};
}

/// Keeps the first rule broken of a sequence of checks (the body of most validate() functions).
class FirstViolation {
 public:
  /// Records {key, value, rule} when !ok and nothing broke before; returns ok.
  bool require(bool ok, const std::string& key, double value, const std::string& rule) {
    if (!ok && first_.ok()) first_ = broken(key, value, rule);
    return ok;
  }
  bool require(bool ok, const std::string& key, const std::string& value, const std::string& rule) {
    if (!ok && first_.ok()) first_ = {key, value, rule};
    return ok;
  }
  /// Records a nested struct's violation as "prefix.key" when nothing broke before.
  void add(const Violation& v, const std::string& prefix) {
    if (!v.ok() && first_.ok()) first_ = v.nested(prefix);
  }
  const Violation& result() const { return first_; }

 private:
  Violation first_;
};

/// Throws core::InputError(source, key, value, rule) for a broken `v`: for code whose callers expect
/// the exception (a solver or model constructed with invalid options).
inline void throw_if_broken(const Violation& v, const std::string& source) {
  if (!v.ok()) throw InputError(source, v.key, v.value, v.rule);
}

/// "must be in [lo, hi]" ("(lo, hi]" when lo is excluded), the bounds as format_number writes them.
inline std::string in_range_rule(double lo, double hi, bool lo_excluded = false) {
  return std::string("must be in ") + (lo_excluded ? "(" : "[") + format_number(lo) + ", " +
         format_number(hi) + "]";
}

}  // namespace fgs::core
