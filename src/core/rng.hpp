#pragma once
/// Deterministic random streams: a stream is fully defined by (seed, stream id), so results do not
/// depend on how work is split across threads.
#include <cstdint>

namespace fgs::core {

/// Largest seed any input accepts: seeds are written to JSON records, whose numbers hold integers
/// exactly only up to 2^53 (9.007e15).
inline constexpr std::uint64_t kMaxSeed = 9'000'000'000'000'000;

/// xoshiro256** generator seeded through SplitMix64 from (seed, stream).
class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t stream);
  /// Next raw 64-bit value.
  std::uint64_t next();
  /// Uniform double in [0, 1).
  double uniform();
  /// Uniform integer in [0, n), n > 0 (unbiased, Lemire's method).
  std::uint32_t below(std::uint32_t n);

 private:
  std::uint64_t s_[4];
};

}  // namespace fgs::core
