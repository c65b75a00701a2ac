// tests/frames/pattern.h — the pixels the toy camera world (camera_world.cc) writes into
// frame number `n` of its camera, and that the toy consumer (watcher_plugin.cc) checks it
// reads: every pixel of every stream depends on n, x and y, so a stale, shifted or copied
// wrong frame is caught (tests/frames_e2e_test.cc).
#pragma once

#include <cstdint>

namespace hrc::test_frames {

inline uint8_t PatternRgb(uint64_t n, uint32_t x, uint32_t y, uint32_t c) {
  return static_cast<uint8_t>((x * 3u + y * 5u + c * 7u + n * 11u) & 0xFFu);
}
// Millimetres; 0 (no depth) on every 97th column, as a real sensor has holes.
inline uint16_t PatternDepth(uint64_t n, uint32_t x, uint32_t y) {
  if (x % 97u == 0) return 0;
  return static_cast<uint16_t>(400u + (x + 2u * y + 13u * n) % 4000u);
}
// The camera's position in the cell frame moves 1 cm along x per frame.
inline double PatternPoseX(uint64_t n) { return 0.01 * static_cast<double>(n); }

}  // namespace hrc::test_frames
