#pragma once
/// A small CSV writer: one header row, then rows of numbers and strings (RFC 4180 quoting).
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace fgs::io {

/// One CSV cell: a double (written with the shortest round-trip digits; NaN as "nan", infinities as
/// "inf"/"-inf"), an integer, or a string (quoted when it holds a comma, quote, CR or LF).
using CsvCell = std::variant<double, std::int64_t, std::string>;

class CsvWriter {
 public:
  /// Columns named by `header` (at least one).
  explicit CsvWriter(std::vector<std::string> header);
  /// Append a row; it must have one cell per column (throws std::invalid_argument otherwise).
  void add_row(const std::vector<CsvCell>& cells);
  /// Convenience: a row of numbers.
  void add_numbers(const std::vector<double>& values);
  std::size_t columns() const { return header_.size(); }
  std::size_t rows() const { return rows_; }
  /// The whole file: header line and rows, each ending in "\n".
  const std::string& str() const { return text_; }

 private:
  std::vector<std::string> header_;
  std::string text_;
  std::size_t rows_ = 0;
};

/// Text of one cell as the writer formats it.
std::string csv_format(const CsvCell& cell);

/// Parse CSV text written by CsvWriter (or any RFC 4180 text) into rows of unquoted fields.
std::vector<std::vector<std::string>> parse_csv(const std::string& text);

}  // namespace fgs::io
