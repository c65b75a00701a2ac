// plugins/allocation/rng.h — the library's only random source: SplitMix64, seeded
// explicitly, integer arithmetic only, so a seed gives the same stream on every machine
// and build (std distributions are implementation-defined; we use none).
#pragma once

#include <cstdint>

namespace hrc::alloc {

// Copyable value; not thread-safe (one per search).
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  Rng(const Rng&) = default;
  Rng& operator=(const Rng&) = default;

  uint64_t Next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n); REQUIRES n > 0. Multiply-shift, no modulo bias worth noting at our n.
  uint32_t Below(uint32_t n) {
    return static_cast<uint32_t>(((Next() >> 32) * static_cast<uint64_t>(n)) >> 32);
  }
  // Uniform in [0, 1) with 53 bits.
  double Unit() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  uint64_t s_;
};

}  // namespace hrc::alloc
