#pragma once
/// Escaping for the XML the io writers emit (SVG plots, VTK files).
#include <string>

namespace fgs::io {

/// `s` with &, <, > and " replaced by their entities (safe in text and in double-quoted attributes).
inline std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace fgs::io
