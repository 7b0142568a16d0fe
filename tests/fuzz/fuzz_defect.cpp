// Fuzz target: defect files (io::parse_defect). Any input must either parse or throw
// core::InputError (anything else escaping is a crash); what parses must pass the spec's own
// validation again (an InputError there is a crash too) and write out as JSON.
#include <cstdint>
#include <optional>
#include <string>

#include "core/error.hpp"
#include "io/defect_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<fgs::defect::DefectSpec> spec;
  try {
    spec = fgs::io::parse_defect(text, "fuzz.toml");
  } catch (const fgs::core::InputError&) {
    return 0;
  }
  spec->validate();
  (void)fgs::io::defect_to_json(*spec).dump();
  return 0;
}
