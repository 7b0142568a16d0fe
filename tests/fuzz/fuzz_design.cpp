// Fuzz target: design files (io::parse_design). Any input must either parse or throw
// core::InputError (anything else escaping is a crash); a design that parses must write back to TOML
// that parses again (an InputError there is a crash too) to the same TOML.
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>

#include "core/error.hpp"
#include "io/design_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<fgs::geometry::Design> design;
  try {
    design = fgs::io::parse_design(text, "fuzz.toml");
  } catch (const fgs::core::InputError&) {
    return 0;
  }
  const std::string once = fgs::io::design_to_toml(*design);
  if (fgs::io::design_to_toml(fgs::io::parse_design(once, "again.toml")) != once) std::abort();
  return 0;
}
