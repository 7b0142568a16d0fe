#include "io/strict_toml.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace fgs::io {

using core::InputError;

namespace {

std::string describe(const toml::node& node) {
  std::ostringstream out;
  if (node.is_string()) {
    out << '"' << node.value<std::string>().value_or("") << '"';
  } else if (node.is_table()) {
    out << "<table>";
  } else if (node.is_array()) {
    out << "<array>";
  } else if (auto i = node.as_integer()) {
    out << i->get();
  } else if (auto f = node.as_floating_point()) {
    out << format_number(f->get());
  } else if (auto b = node.as_boolean()) {
    out << (b->get() ? "true" : "false");
  } else {
    out << "<date/time>";
  }
  return out.str();
}

std::string range_rule(const Range& r) {
  const bool lo = r.min > -1e299, hi = r.max < 1e299;
  if (lo && hi) return std::string("must be in ") + (r.min_exclusive ? "(" : "[") +
                       format_number(r.min) + ", " + format_number(r.max) + "]";
  if (lo) return std::string("must be ") + (r.min_exclusive ? "> " : ">= ") + format_number(r.min);
  if (hi) return "must be <= " + format_number(r.max);
  return "";
}

/// The rule a number `v` outside `r` breaks: NaN and infinity are named as such.
std::string number_rule(double v, const Range& r) {
  const std::string range = range_rule(r);
  if (std::isfinite(v)) return range;
  return "must be a finite number" + (range.empty() ? std::string() : ", " + range.substr(std::string("must be ").size()));
}

bool in_range(double v, const Range& r) {
  if (!std::isfinite(v)) return false;
  if (r.min_exclusive ? !(v > r.min) : !(v >= r.min)) return false;
  return v <= r.max;
}

std::optional<double> as_number(const toml::node& node) {
  if (auto i = node.as_integer()) return double(i->get());
  if (auto f = node.as_floating_point()) return f->get();
  return std::nullopt;
}

}  // namespace

// ---------------------------------------------------------------- StrictTable

StrictTable::StrictTable(const StrictDocument* doc, const toml::table* table, std::string prefix)
    : doc_(doc), table_(table), prefix_(std::move(prefix)) {}

const std::string& StrictTable::file() const { return doc_->file_; }

std::string StrictTable::path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void StrictTable::fail(const std::string& key, const std::string& value,
                       const std::string& rule) const {
  throw InputError(file(), path(key), value, rule);
}

bool StrictTable::has(const std::string& key) const { return table_->get(key) != nullptr; }

void StrictTable::ignore(const std::string& key) const { doc_->consumed_.insert(path(key)); }

const toml::node* StrictTable::get(const std::string& key) const {
  const toml::node* node = table_->get(key);
  if (node) doc_->consumed_.insert(path(key));
  return node;
}

double StrictTable::number(const std::string& key, Range range) const {
  const toml::node* node = get(key);
  if (!node) fail(key, "", "is required (a number" + (range_rule(range).empty() ? std::string() : ", " + range_rule(range)) + ")");
  auto v = as_number(*node);
  if (!v) fail(key, describe(*node), "must be a number");
  if (!in_range(*v, range)) fail(key, describe(*node), number_rule(*v, range));
  return *v;
}

double StrictTable::number_or(const std::string& key, double fallback, Range range) const {
  return has(key) ? number(key, range) : fallback;
}

std::int64_t StrictTable::integer(const std::string& key, Range range) const {
  const toml::node* node = get(key);
  if (!node) fail(key, "", "is required (an integer)");
  auto i = node->as_integer();
  if (!i) fail(key, describe(*node), "must be an integer");
  if (!in_range(double(i->get()), range)) fail(key, describe(*node), range_rule(range));
  return i->get();
}

std::int64_t StrictTable::integer_or(const std::string& key, std::int64_t fallback,
                                     Range range) const {
  return has(key) ? integer(key, range) : fallback;
}

int StrictTable::int_or(const std::string& key, int fallback) const {
  if (!has(key)) return fallback;
  const std::int64_t i = integer(key);
  return static_cast<int>(std::clamp<std::int64_t>(i, std::numeric_limits<int>::min(),
                                                   std::numeric_limits<int>::max()));
}

void StrictTable::refuse(const std::string& dotted_key, const std::string& value,
                         const std::string& rule) const {
  const toml::node* node = table_->at_path(dotted_key).node();
  const bool scalar = node && !node->is_table() && !node->is_array();
  fail(dotted_key, scalar ? describe(*node) : value, rule);
}

std::string StrictTable::string(const std::string& key,
                                const std::vector<std::string>& allowed) const {
  const toml::node* node = get(key);
  if (!node) fail(key, "", "is required (a string)");
  auto s = node->as_string();
  if (!s) fail(key, describe(*node), "must be a string");
  std::string value = s->get();
  if (!allowed.empty()) {
    bool ok = false;
    std::string list;
    for (const auto& a : allowed) {
      ok = ok || a == value;
      list += (list.empty() ? "" : ", ") + a;
    }
    if (!ok) fail(key, describe(*node), "must be one of: " + list);
  }
  return value;
}

std::string StrictTable::string_or(const std::string& key, const std::string& fallback,
                                   const std::vector<std::string>& allowed) const {
  return has(key) ? string(key, allowed) : fallback;
}

bool StrictTable::boolean_or(const std::string& key, bool fallback) const {
  const toml::node* node = get(key);
  if (!node) return fallback;
  auto b = node->as_boolean();
  if (!b) fail(key, describe(*node), "must be true or false");
  return b->get();
}

std::vector<double> StrictTable::numbers(const std::string& key, std::size_t min_len,
                                         std::size_t max_len, Range range) const {
  const toml::node* node = get(key);
  if (!node) fail(key, "", "is required (an array of numbers)");
  auto arr = node->as_array();
  if (!arr) fail(key, describe(*node), "must be an array of numbers");
  if (arr->size() < min_len || arr->size() > max_len)
    fail(key, std::to_string(arr->size()) + " entries",
         "must have " + (min_len == max_len ? std::to_string(min_len)
                                            : "between " + std::to_string(min_len) + " and " +
                                                  std::to_string(max_len)) +
             " entries");
  std::vector<double> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto v = as_number(*arr->get(i));
    const std::string k = key + "[" + std::to_string(i) + "]";
    if (!v) fail(k, describe(*arr->get(i)), "must be a number");
    if (!in_range(*v, range)) fail(k, describe(*arr->get(i)), number_rule(*v, range));
    out.push_back(*v);
  }
  return out;
}

StrictTable StrictTable::table(const std::string& key) const {
  auto t = table_opt(key);
  if (!t) fail(key, "", "is required (a table [" + path(key) + "])");
  return *t;
}

std::optional<StrictTable> StrictTable::table_opt(const std::string& key) const {
  const toml::node* node = get(key);
  if (!node) return std::nullopt;
  auto t = node->as_table();
  if (!t) fail(key, describe(*node), "must be a table");
  return StrictTable(doc_, t, path(key));
}

std::vector<StrictTable> StrictTable::tables(const std::string& key) const {
  std::vector<StrictTable> out;
  const toml::node* node = get(key);
  if (!node) return out;
  auto arr = node->as_array();
  if (!arr) fail(key, describe(*node), "must be an array of tables ([[" + path(key) + "]])");
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto t = arr->get(i)->as_table();
    if (!t) fail(key, describe(*arr->get(i)), "entries must be tables");
    out.push_back(StrictTable(doc_, t, path(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

// ------------------------------------------------------------- StrictDocument

StrictDocument::StrictDocument() = default;
StrictDocument::StrictDocument(StrictDocument&&) noexcept = default;
StrictDocument& StrictDocument::operator=(StrictDocument&&) noexcept = default;
StrictDocument::~StrictDocument() = default;

StrictDocument StrictDocument::from_string(const std::string& text, const std::string& name) {
  StrictDocument doc;
  doc.file_ = name;
  try {
    doc.table_ = std::make_unique<toml::table>(toml::parse(text, name));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw InputError(name, "", "",
                     "malformed TOML at line " + std::to_string(b.line) + ", column " +
                         std::to_string(b.column) + ": " + std::string(e.description()));
  }
  return doc;
}

StrictDocument StrictDocument::from_file(const std::string& path) {
  // Bounded: an input file is a few kB; a device or a huge file named by mistake is refused instead
  // of read to the end.
  constexpr std::size_t kMaxBytes = 16u << 20;
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) throw InputError(path, "", "", "file not found");
  if (std::filesystem::is_directory(st)) throw InputError(path, "", "", "is a folder, not a file");
  if (!std::filesystem::is_regular_file(st)) throw InputError(path, "", "", "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "", std::string("cannot be opened for reading: ") + std::strerror(errno));
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, std::size_t(in.gcount()));
    if (text.size() > kMaxBytes) throw InputError(path, "", "", "is larger than 16 MiB: not an input file");
  }
  if (in.bad()) throw InputError(path, "", "", std::string("cannot be read: ") + std::strerror(errno));
  return from_string(text, path);
}

StrictTable StrictDocument::root() const { return StrictTable(this, table_.get(), ""); }

void StrictDocument::require_schema(std::int64_t expected) const {
  const auto v = root().integer("schema_version");
  if (v != expected)
    root().fail("schema_version", std::to_string(v),
                "unsupported schema version (this fgscaffold reads version " +
                    std::to_string(expected) + ")");
}

namespace {
void check_consumed(const toml::table& table, const std::string& prefix,
                    const std::set<std::string>& consumed, const std::string& file) {
  for (const auto& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (!consumed.count(key)) throw InputError(file, key, describe(node), "unknown key");
    if (auto t = node.as_table()) check_consumed(*t, key, consumed, file);
    if (auto a = node.as_array()) {
      for (std::size_t i = 0; i < a->size(); ++i)
        if (auto t = a->get(i)->as_table())
          check_consumed(*t, key + "[" + std::to_string(i) + "]", consumed, file);
    }
  }
}
}  // namespace

void StrictDocument::finish() const { check_consumed(*table_, "", consumed_, file_); }

}  // namespace fgs::io
