// sim/draw/draw.h — keyed random draws for the simulated worlds: a draw is a pure function
// of (seed, key), so a world needs no generator state to resume after a restart and the
// order in which it asks does not change what it gets (sim/draw/README.md).
//
// Not a stream generator: for many draws per frame (sensor noise) use a seeded stream.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace hrc::sim {

inline constexpr uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;

// FNV-1a, 64-bit, continued over n more bytes from the running hash h (start from
// kFnv1aOffset): hashes of several pieces chain through h.
inline uint64_t Fnv1aAppend(uint64_t h, const void* data, size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

// FNV-1a, 64-bit, of the key's bytes.
constexpr uint64_t Fnv1a(std::string_view s) {
  uint64_t h = kFnv1aOffset;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

// The SplitMix64 finaliser: a bijective mix of 64 bits.
constexpr uint64_t SplitMix(uint64_t x) {
  uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The SplitMix64 stream generator: returns the next output and advances `state`. The
// stream seeded with s gives SplitMix(s), SplitMix(s + golden), ... (seeding xoshiro).
constexpr uint64_t SplitMixNext(uint64_t& state) {
  const uint64_t out = SplitMix(state);
  state += 0x9E3779B97F4A7C15ull;
  return out;
}

// Uniform in [0, 1), 53 bits, from (seed, key).
constexpr double Uniform01(uint64_t seed, std::string_view key) {
  return static_cast<double>(SplitMix(seed ^ Fnv1a(key)) >> 11) * 0x1.0p-53;
}

// Uniform in [lo, hi).
constexpr double Uniform(uint64_t seed, std::string_view key, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(seed, key);
}

// True with probability p.
constexpr bool Chance(uint64_t seed, std::string_view key, double p) {
  return Uniform01(seed, key) < p;
}

}  // namespace hrc::sim
