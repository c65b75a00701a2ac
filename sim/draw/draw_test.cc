#include "sim/draw/draw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace hrc::sim {
namespace {

TEST(Draw, Fnv1aMatchesTheReferenceVectors) {
  // The published FNV-1a 64 test vectors.
  EXPECT_EQ(Fnv1a(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(Fnv1a("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(Fnv1a("foobar"), 0x85944171f73967e8ull);
  // The running form, in pieces, is the same hash.
  EXPECT_EQ(Fnv1aAppend(Fnv1aAppend(kFnv1aOffset, "foo", 3), "bar", 3), Fnv1a("foobar"));
}

TEST(Draw, SplitMixMatchesTheReferenceSequence) {
  // SplitMix64 seeded with 0: the generator's first outputs are SplitMix(k * golden).
  EXPECT_EQ(SplitMix(0), 0xe220a8397b1dcdafull);
  EXPECT_EQ(SplitMix(0x9E3779B97F4A7C15ull), 0x6e789e6aa1b965f4ull);
}

TEST(Draw, TheStreamIsTheFinaliserOfSuccessiveGoldenSteps) {
  uint64_t state = 0;
  EXPECT_EQ(SplitMixNext(state), 0xe220a8397b1dcdafull);  // splitmix64 seeded 0: 1st output
  EXPECT_EQ(SplitMixNext(state), 0x6e789e6aa1b965f4ull);  // 2nd
  EXPECT_EQ(state, 2 * 0x9E3779B97F4A7C15ull);
}

TEST(Draw, SameKeySameDrawOtherKeyOtherDraw) {
  EXPECT_EQ(Uniform01(7, "leg#1"), Uniform01(7, "leg#1"));
  EXPECT_NE(Uniform01(7, "leg#1"), Uniform01(7, "leg#2"));
  EXPECT_NE(Uniform01(7, "leg#1"), Uniform01(8, "leg#1"));
}

TEST(Draw, UniformIsInRangeAndRoughlyFlat) {
  int below_half = 0;
  double sum = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = Uniform(3, "k" + std::to_string(i), 2.0, 4.0);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 4.0);
    sum += u;
    below_half += u < 3.0;
  }
  EXPECT_NEAR(sum / n, 3.0, 0.02);
  EXPECT_NEAR(below_half / static_cast<double>(n), 0.5, 0.02);
  int hits = 0;
  for (int i = 0; i < n; ++i) hits += Chance(5, "c" + std::to_string(i), 0.25);
  EXPECT_NEAR(hits / static_cast<double>(n), 0.25, 0.015);
}

}  // namespace
}  // namespace hrc::sim
