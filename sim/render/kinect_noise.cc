// sim/render/kinect_noise.cc — ApplyKinectNoise (sim/render/kinect_noise.h): xoshiro256**
// seeded by splitmix64, a 4096-entry table of normal quantiles built with an exp and a cos of
// our own (libm's may differ between machines in the last bit), and one pass over the frame.
#include "sim/render/kinect_noise.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

#include "sim/draw/draw.h"

namespace hrc::sim {
namespace {

class Xoshiro256ss {
 public:
  explicit Xoshiro256ss(uint64_t seed) {
    for (auto& w : s_) w = SplitMixNext(seed);
  }
  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// exp(y) for y <= 0 (down to about -50): Taylor series of exp(y / 64), squared six times.
double ExpNonPositive(double y) {
  const double r = y / 64.0;
  double term = 1, sum = 1;
  for (int k = 1; k <= 24; ++k) {
    term *= r / k;
    sum += term;
  }
  for (int i = 0; i < 6; ++i) sum *= sum;
  return sum;
}

// cos(x) for x in [0, pi]: Taylor series (converges well there with 30 terms).
double CosSeries(double x) {
  double term = 1, sum = 1;
  for (int k = 1; k <= 30; ++k) {
    term *= -x * x / ((2.0 * k - 1) * (2.0 * k));
    sum += term;
  }
  return sum;
}

constexpr int kTableBits = 12;
constexpr int kTable = 1 << kTableBits;

// The 4096 quantiles Phi^-1((i + 0.5) / 4096), by Simpson integration of the density on a
// 1/1024 grid to 8 sigma and linear interpolation of the inverse; rescaled to variance 1.
std::array<float, kTable> BuildNormalTable() {
  constexpr double kH = 1.0 / 1024;
  constexpr int kSteps = 8 * 1024;
  constexpr double kInvSqrt2Pi = 0.39894228040143267794;
  auto pdf = [](double x) { return kInvSqrt2Pi * ExpNonPositive(-0.5 * x * x); };
  static double cdf[kSteps + 1];  // built once, under the caller's static initialisation
  cdf[0] = 0.5;
  for (int j = 0; j < kSteps; ++j) {
    const double x0 = j * kH, x1 = (j + 1) * kH;
    cdf[j + 1] = cdf[j] + kH / 6 * (pdf(x0) + 4 * pdf(0.5 * (x0 + x1)) + pdf(x1));
  }
  std::array<double, kTable> q{};
  int j = 0;
  for (int i = kTable / 2; i < kTable; ++i) {
    const double p = (i + 0.5) / kTable;
    while (j < kSteps - 1 && cdf[j + 1] < p) ++j;
    const double f = (p - cdf[j]) / (cdf[j + 1] - cdf[j]);
    q[i] = (j + f) * kH;
    q[kTable - 1 - i] = -q[i];
  }
  double var = 0;
  for (double v : q) var += v * v;
  var /= kTable;
  const double scale = 1.0 / std::sqrt(var);
  std::array<float, kTable> t{};
  for (int i = 0; i < kTable; ++i) t[i] = static_cast<float>(q[i] * scale);
  return t;
}

const std::array<float, kTable>& NormalTable() {
  static const std::array<float, kTable> table = BuildNormalTable();
  return table;
}

inline int RoundPositive(float x) { return static_cast<int>(x + 0.5f); }

}  // namespace

uint64_t FrameSeed(uint64_t run_seed, uint64_t frame) {
  uint64_t x = run_seed;
  const uint64_t a = SplitMixNext(x);
  x = a ^ frame;
  return SplitMixNext(x);
}

float StandardNormalQuantile(uint32_t bits) { return NormalTable()[bits & (kTable - 1)]; }

namespace {

// Depth of one row: quantised through disparity (if `Quantise`), out-of-range, grazing and
// edge readings set to 0. zs/up/down: this row and its neighbours (the row itself at the
// image border). Float selects only, so that the loop vectorises.
struct RowParams {
  float f8, min_mm, max_mm, cos_min, jump;
};

template <bool Quantise>
void DepthRow(const RowParams& p, const float* __restrict zs, const float* __restrict up,
              const float* __restrict down, const float* __restrict cs,
              const float* __restrict noisy, uint16_t* __restrict d16, int W) {
  auto one = [&](int u, float left, float right) {
    const float z = zs[u];
    float zq = noisy[u];
    if constexpr (Quantise) {
      float d = p.f8 / zq + 0.5f;                   // disparity steps, rounded below
      d = std::min(std::max(d, 0.0f), 1048576.0f);  // a safe int conversion for any zq
      const float q = static_cast<float>(static_cast<int32_t>(d));
      zq = p.f8 / q;  // +inf for q = 0: out of range below
    }
    const float m = zq * 1000.0f;
    float mm = m >= p.min_mm ? m : 0.0f;
    mm = m <= p.max_mm ? mm : 0.0f;
    mm = z > 0 ? mm : 0.0f;
    mm = cs[u] >= p.cos_min ? mm : 0.0f;
    // A neighbour more than jump * (the nearer depth) away, or without depth (nearer = 0).
    mm = std::fabs(z - left) > p.jump * std::min(z, left) ? 0.0f : mm;
    mm = std::fabs(z - right) > p.jump * std::min(z, right) ? 0.0f : mm;
    mm = std::fabs(z - up[u]) > p.jump * std::min(z, up[u]) ? 0.0f : mm;
    mm = std::fabs(z - down[u]) > p.jump * std::min(z, down[u]) ? 0.0f : mm;
    d16[u] = static_cast<uint16_t>(static_cast<int32_t>(mm + 0.5f));
  };
  if (W == 1) {
    one(0, zs[0], zs[0]);
    return;
  }
  one(0, zs[0], zs[1]);
  for (int u = 1; u < W - 1; ++u) one(u, zs[u - 1], zs[u + 1]);
  one(W - 1, zs[W - 2], zs[W - 1]);
}

}  // namespace

void ApplyKinectNoise(RenderOutput& out, const CameraIntrinsics& camera, uint64_t seed,
                      const NoiseConfig& config) {
  const int W = out.width, H = out.height;
  if (W != camera.width || H != camera.height || W <= 0 || H <= 0) return;
  const float* table = NormalTable().data();
  Xoshiro256ss rng(seed);

  const bool quantise = config.disparity_subpixel > 0;
  RowParams p;
  p.f8 = static_cast<float>(config.disparity_focal_px * config.baseline_m *
                            (quantise ? config.disparity_subpixel : 1));
  p.min_mm = static_cast<float>(config.min_depth_m * 1000.0);
  p.max_mm = static_cast<float>(config.max_depth_m * 1000.0);
  constexpr double kPi = 3.14159265358979323846;
  p.cos_min = config.max_incidence_deg >= 90
                  ? -1.0f
                  : static_cast<float>(CosSeries(config.max_incidence_deg * kPi / 180));
  // jump * 0 is NaN for an infinite jump: the comparison fails and nothing is dropped.
  p.jump = config.edge_jump_rel > 0 ? static_cast<float>(config.edge_jump_rel)
                                    : std::numeric_limits<float>::infinity();
  const float k_axial = static_cast<float>(config.axial_sigma_per_m2);
  // Colour: (a + b - 15) for the two uniform nibbles of a random byte has sigma sqrt(42.5);
  // the scale is in 1/256 levels.
  const auto rgb_k = static_cast<int16_t>(
      RoundPositive(static_cast<float>(std::min(config.rgb_sigma, 6.5) / std::sqrt(42.5) * 256)));

  // Per row: W / 4 words for the depth samples (16 bits each, 12 used), 3 W / 8 words for
  // the colour bytes.
  const int depth_words = (W + 3) / 4, rgb_words = (3 * W + 7) / 8;
  out.noise_bits.resize(size_t(depth_words + rgb_words));
  out.noisy_z.resize(size_t(W));
  uint64_t* bits = out.noise_bits.data();
  float* noisy = out.noisy_z.data();
  const float* zs = out.depth_m.data();
  const float* cs = out.cos_incidence.data();
  for (int v = 0; v < H; ++v) {
    for (int j = 0; j < depth_words + rgb_words; ++j) bits[j] = rng.Next();
    const float* row = zs + size_t(v) * W;
    // The random words as bytes in little-endian order on every machine: on a little-endian
    // one that is their memory, read directly (vectorisable); elsewhere, shifts.
    const auto* bytes = reinterpret_cast<const uint8_t*>(bits);
    for (int u = 0; u < W; ++u) {
      uint32_t b;
      if constexpr (std::endian::native == std::endian::little) {
        b = uint32_t(bytes[2 * u]) | uint32_t(bytes[2 * u + 1]) << 8;
      } else {
        b = static_cast<uint32_t>(bits[u >> 2] >> (16 * (u & 3)));
      }
      noisy[u] = row[u] + k_axial * row[u] * row[u] * table[b & (kTable - 1)];
    }
    const float* up = v > 0 ? row - W : row;
    const float* down = v + 1 < H ? row + W : row;
    uint16_t* d16 = out.depth16.data() + size_t(v) * W;
    if (quantise) {
      DepthRow<true>(p, row, up, down, cs + size_t(v) * W, noisy, d16, W);
    } else {
      DepthRow<false>(p, row, up, down, cs + size_t(v) * W, noisy, d16, W);
    }
    if (rgb_k > 0) {
      uint8_t* rgb = out.rgb8.data() + size_t(v) * W * 3;
      const uint64_t* cw = bits + depth_words;
      const auto* cb = bytes + 8 * depth_words;
      const int n = 3 * W;
      for (int j = 0; j < n; ++j) {
        uint32_t r;
        if constexpr (std::endian::native == std::endian::little) {
          r = cb[j];
        } else {
          r = static_cast<uint32_t>(cw[j >> 3] >> (8 * (j & 7))) & 255;
        }
        // 16-bit lanes (|s * rgb_k| <= 15 * 255 < 2^15 for rgb_sigma <= 6.5; clamped below).
        const auto s = static_cast<int16_t>(int16_t(r & 15) + int16_t(r >> 4) - 15);
        const auto x = static_cast<int16_t>(int16_t(rgb[j]) + int16_t((s * rgb_k + 128) >> 8));
        rgb[j] = static_cast<uint8_t>(x < 0 ? 0 : (x > 255 ? 255 : x));
      }
    }
  }
}

}  // namespace hrc::sim
