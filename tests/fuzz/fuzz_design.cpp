// Fuzz target: design files (io::parse_design). Any input must either parse or throw
// core::InputError; a design that parses must write back to TOML that parses to the same TOML.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "io/design_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto design = fgs::io::parse_design(text, "fuzz.toml");
    const std::string once = fgs::io::design_to_toml(design);
    if (fgs::io::design_to_toml(fgs::io::parse_design(once, "again.toml")) != once) std::abort();
  } catch (const fgs::core::InputError&) {
  }
  return 0;
}
