#include "core/rng.hpp"

namespace fgs::core {

namespace {
std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Rng::Rng(std::uint64_t seed, std::uint64_t stream) {
  // Mix the stream id through its own SplitMix step so neighbouring ids give unrelated states.
  std::uint64_t x = seed;
  std::uint64_t y = stream * 0xD1B54A32D192ED03ULL + 0x8CB92BA72F3D8DD7ULL;
  x ^= splitmix64(y);
  for (auto& s : s_) s = splitmix64(x);
}

std::uint64_t Rng::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return double(next() >> 11) * 0x1.0p-53; }

std::uint32_t Rng::below(std::uint32_t n) {
  std::uint64_t m = (next() >> 32) * std::uint64_t(n);
  std::uint32_t low = std::uint32_t(m);
  if (low < n) {
    const std::uint32_t threshold = std::uint32_t(-n) % n;
    while (low < threshold) {
      m = (next() >> 32) * std::uint64_t(n);
      low = std::uint32_t(m);
    }
  }
  return std::uint32_t(m >> 32);
}

}  // namespace fgs::core
