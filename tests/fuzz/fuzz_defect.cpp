// Fuzz target: defect files (io::parse_defect). Any input must either parse into a spec that passes
// its own validation or throw core::InputError.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "io/defect_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto spec = fgs::io::parse_defect(text, "fuzz.toml");
    spec.validate();                        // what load_defect returns is valid: this must not throw
    (void)fgs::io::defect_to_json(spec).dump();
  } catch (const fgs::core::InputError&) {
  }
  return 0;
}
