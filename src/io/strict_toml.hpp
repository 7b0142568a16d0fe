#pragma once
/// Strict TOML reading: every key a caller does not consume is an error, every value is checked for
/// type and range, and every error names file, key (dotted path), value and rule (core::InputError).
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/format.hpp"

namespace toml {
inline namespace v3 {
class table;
class node;
}  // namespace v3
}  // namespace toml

namespace fgs::io {

/// Inclusive numeric range used in rules; a bound of +-infinity means unbounded on that side.
struct Range {
  double min = -1e300;
  double max = 1e300;
  bool min_exclusive = false;  ///< if true the rule is value > min
};

class StrictDocument;

/// One table of a strict document. Cheap to copy; valid while its document lives.
class StrictTable {
 public:
  /// Required number (integer or float) in range.
  double number(const std::string& key, Range range = {}) const;
  /// Optional number with default (the default is not range-checked).
  double number_or(const std::string& key, double fallback, Range range = {}) const;
  /// Required integer in range.
  std::int64_t integer(const std::string& key, Range range = {}) const;
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, Range range = {}) const;
  /// Optional integer for an int field whose rule an options struct owns: type-checked only, and
  /// saturated to int's range (every such rule lies inside it, so the options still refuse it).
  int int_or(const std::string& key, int fallback) const;
  /// Required string; if `allowed` is non-empty the value must be one of them.
  std::string string(const std::string& key, const std::vector<std::string>& allowed = {}) const;
  std::string string_or(const std::string& key, const std::string& fallback,
                        const std::vector<std::string>& allowed = {}) const;
  bool boolean_or(const std::string& key, bool fallback) const;
  /// Array of numbers with length in [min_len, max_len], each in range.
  std::vector<double> numbers(const std::string& key, std::size_t min_len, std::size_t max_len,
                              Range range = {}) const;
  /// Sub-table (required / optional).
  StrictTable table(const std::string& key) const;
  std::optional<StrictTable> table_opt(const std::string& key) const;
  /// Array of tables ([[key]]); empty if absent.
  std::vector<StrictTable> tables(const std::string& key) const;
  /// True if the key is present (does not consume it).
  bool has(const std::string& key) const;
  /// Mark a key as consumed without reading it (e.g. informational keys).
  void ignore(const std::string& key) const;

  /// Dotted path of a key in this table, e.g. "profile.pore_mm".
  std::string path(const std::string& key) const;
  /// The source file name used in messages.
  const std::string& file() const;
  /// Throw an InputError for a key of this table.
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& rule) const;
  /// Refuse an options rule broken at `dotted_key` (a key of this table or of its sub-tables, e.g.
  /// "mesh.fe_factor" or "screws.positions_mm[0]"): the value shown is the file's text where the
  /// file holds a number, string or boolean there (an integer saturated on reading would otherwise
  /// show the saturated value), else `value` (the owner's, e.g. an array's entry count).
  [[noreturn]] void refuse(const std::string& dotted_key, const std::string& value,
                           const std::string& rule) const;

 private:
  friend class StrictDocument;
  StrictTable(const StrictDocument* doc, const toml::table* table, std::string prefix);
  const toml::node* get(const std::string& key) const;  // marks consumed
  const StrictDocument* doc_;
  const toml::table* table_;
  std::string prefix_;
};

/// A parsed TOML file. Read through root(); call finish() when done to reject unknown keys.
class StrictDocument {
 public:
  /// Parse a file; a missing file or a syntax error throws InputError (with line and column).
  static StrictDocument from_file(const std::string& path);
  /// Parse text; `name` is used as the file name in messages.
  static StrictDocument from_string(const std::string& text, const std::string& name);
  StrictDocument(StrictDocument&&) noexcept;
  StrictDocument& operator=(StrictDocument&&) noexcept;
  ~StrictDocument();

  StrictTable root() const;
  /// Throws InputError naming the first key that no reader consumed ("unknown key").
  void finish() const;
  /// Check `schema_version` at the root: required, integer, equal to `expected`.
  void require_schema(std::int64_t expected) const;
  const std::string& file() const { return file_; }

 private:
  friend class StrictTable;
  StrictDocument();
  std::string file_;
  std::unique_ptr<toml::table> table_;
  mutable std::set<std::string> consumed_;
};

/// Round-trip text of a double for messages and TOML output (core/format.hpp).
using core::format_number;

}  // namespace fgs::io
