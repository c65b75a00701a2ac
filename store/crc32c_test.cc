// store/crc32c_test.cc — both CRC32C implementations against RFC 3720 (B.4) vectors.
#include "store/crc32c.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hrc::store::crc32c {
namespace {

struct Vector {
  std::vector<uint8_t> data;
  uint32_t crc;
};

std::vector<Vector> Rfc3720Vectors() {
  std::vector<Vector> v;
  v.push_back({std::vector<uint8_t>(32, 0x00), 0x8A9136AAu});
  v.push_back({std::vector<uint8_t>(32, 0xFF), 0x62A8AB43u});
  std::vector<uint8_t> inc(32), dec(32);
  for (int i = 0; i < 32; ++i) {
    inc[i] = static_cast<uint8_t>(i);
    dec[i] = static_cast<uint8_t>(31 - i);
  }
  v.push_back({inc, 0x46DD794Eu});
  v.push_back({dec, 0x113FDB5Cu});
  // iSCSI read command PDU (RFC 3720 B.4).
  std::vector<uint8_t> pdu = {0x01, 0xc0, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                              0x00, 0x00, 0x00, 0x00, 0x00, 0x14, 0x00, 0x00, 0x00, 0x00, 0x00,
                              0x04, 0x00, 0x00, 0x00, 0x00, 0x14, 0x00, 0x00, 0x00, 0x18, 0x28,
                              0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00,
                              0x00, 0x00, 0x00, 0x00};
  v.push_back({pdu, 0xD9963A56u});
  return v;
}

TEST(Crc32c, PortableMatchesRfc3720) {
  for (const auto& v : Rfc3720Vectors()) {
    EXPECT_EQ(ExtendPortable(0, v.data.data(), v.data.size()), v.crc);
  }
  EXPECT_EQ(ExtendPortable(0, "123456789", 9), 0xE3069283u);
}

TEST(Crc32c, HardwareMatchesRfc3720) {
  if (!HasHardware()) GTEST_SKIP() << "CPU without SSE4.2";
  for (const auto& v : Rfc3720Vectors()) {
    EXPECT_EQ(ExtendHardware(0, v.data.data(), v.data.size()), v.crc);
  }
  EXPECT_EQ(ExtendHardware(0, "123456789", 9), 0xE3069283u);
}

TEST(Crc32c, ExtendIsConcatenationAtEveryAlignmentAndLength) {
  std::string s;
  for (int i = 0; i < 300; ++i) s.push_back(static_cast<char>((i * 131 + 7) & 0xFF));
  for (size_t start = 0; start < 9; ++start) {
    for (size_t len = 0; start + len <= s.size(); len += 13) {
      const char* p = s.data() + start;
      uint32_t whole = ExtendPortable(0, p, len);
      EXPECT_EQ(Value(p, len), whole);
      if (HasHardware()) {
        EXPECT_EQ(ExtendHardware(0, p, len), whole);
      }
      size_t half = len / 2;
      EXPECT_EQ(Extend(Extend(0, p, half), p + half, len - half), whole);
    }
  }
}

}  // namespace
}  // namespace hrc::store::crc32c
