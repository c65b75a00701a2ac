// store/crc32c.h — CRC32C (Castagnoli), the checksum of every segment header,
// record header, record chain and snapshot (docs/log-format.md).
//
// Uses the SSE4.2 crc32 instruction when the CPU has it (checked once at run
// time with cpuid) and a slicing table otherwise; both give the same values and
// are tested against the RFC 3720 vectors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace hrc::store::crc32c {

// CRC32C of data[0..n), continuing from `crc` (the CRC of what came before;
// 0 to start). Extend(Extend(0, a), b) == Value(a ++ b). [thread-safe, pure]
uint32_t Extend(uint32_t crc, const void* data, size_t n);

inline uint32_t Value(const void* data, size_t n) { return Extend(0, data, n); }
inline uint32_t Value(std::string_view s) { return Extend(0, s.data(), s.size()); }

// The two implementations, exposed so the tests can check both.
uint32_t ExtendPortable(uint32_t crc, const void* data, size_t n);
// REQUIRES: HasHardware().
uint32_t ExtendHardware(uint32_t crc, const void* data, size_t n);
bool HasHardware();

}  // namespace hrc::store::crc32c
