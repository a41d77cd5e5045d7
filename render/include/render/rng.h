// The project's random numbers: xoshiro256+ seeded by splitmix64, and a seed
// hash, so that every stream is a pure function of (seed, indices): results do
// not depend on thread counts or the order of work. std:: distributions are
// avoided since their output differs across standard libraries.
#pragma once

#include <cstdint>
#include <initializer_list>

namespace hairceres {

inline uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A seed from a seed and a list of indices (pixel, sample, node, ...).
inline uint64_t HashSeed(uint64_t seed, std::initializer_list<uint64_t> indices) {
  uint64_t h = SplitMix64(&seed);
  for (uint64_t i : indices) {
    uint64_t x = h ^ (i * 0xd1342543de82ef95ULL + 0x632be59bd9b4e019ULL);
    h = SplitMix64(&x);
  }
  return h;
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    for (uint64_t& w : s_) w = SplitMix64(&seed);
  }
  uint64_t NextU64() {
    const uint64_t result = s_[0] + s_[3];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = (s_[3] << 45) | (s_[3] >> 19);
    return result;
  }
  // Uniform in the open interval (0, 1): never 0 or 1, so logs stay finite.
  double Uniform() { return (static_cast<double>(NextU64() >> 11) + 0.5) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  uint64_t s_[4];
};

}  // namespace hairceres
