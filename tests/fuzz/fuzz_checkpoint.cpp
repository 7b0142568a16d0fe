// Fuzz target: checkpoint files (evaluate::decode_checkpoint) under the key "fuzz". Bytes either are refused
// (nullopt: another run's, truncated or corrupt) or decode into a state whose encoding decodes again to
// the same encoding.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "evaluate/checkpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const auto state = fgs::evaluate::decode_checkpoint(bytes, "fuzz");
  if (!state) return 0;
  const std::string once = fgs::evaluate::encode_checkpoint(*state, "fuzz");
  const auto again = fgs::evaluate::decode_checkpoint(once, "fuzz");
  if (!again || fgs::evaluate::encode_checkpoint(*again, "fuzz") != once) std::abort();
  return 0;
}
