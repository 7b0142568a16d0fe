// Fuzz target: study files (io::parse_study), with relative paths resolved against the shipped
// designs/studies folder so that the seeds reach the design, variable and fidelity readers. Any input
// must either parse or throw core::InputError.
#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "io/study_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto study = fgs::io::parse_study(text, "fuzz.toml", FGS_SOURCE_DIR "/designs/studies");
    (void)fgs::study::apply_variables(study, fgs::study::variable_values(study, study.base));
  } catch (const fgs::core::InputError&) {
  }
  return 0;
}
