#include "core/format.hpp"

#include <charconv>

namespace fgs::core {

std::string format_number(double value) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, res.ptr);
}

}  // namespace fgs::core
