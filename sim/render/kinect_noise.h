// sim/render/kinect_noise.h — the Kinect v1 depth and colour noise model applied to an ideal
// frame from Render (sim/render/render.h): axial Gaussian noise growing with z^2, depth
// quantised through 1/8-pixel disparity steps, no reading at grazing angles, at depth
// discontinuities and out of range, and a little colour noise. Seeded and deterministic:
// the same frame, config and seed give the same bytes on every machine (the generator and
// the normal table use integer and IEEE +, -, *, /, sqrt only; no libm, no std::
// distributions). Figures and reasons: sim/render/README.md, "Noise model".
#pragma once

#include <cstdint>

#include "sim/render/camera.h"
#include "sim/render/render.h"

namespace hrc::sim {

struct NoiseConfig {
  // Axial depth noise: sigma_z = axial_sigma_per_m2 * z^2 (sigma, z in metres).
  // Default: 0.0015 (1.5 mm at 1 m, 6 mm at 2 m). 0 disables.
  double axial_sigma_per_m2 = 0.0015;
  // Depth is quantised through disparity d = focal * baseline / z, in steps of
  // 1 / disparity_subpixel pixel. Defaults: the Kinect v1's IR camera (580 px, 0.075 m, 1/8 px).
  // disparity_subpixel = 0 disables quantisation (depth is then rounded to 1 mm only).
  double disparity_focal_px = 580.0;
  double baseline_m = 0.075;
  int disparity_subpixel = 8;
  // Readings outside [min_depth_m, max_depth_m] (after noise) become 0. Defaults: 0.4, 4.0.
  double min_depth_m = 0.4;
  double max_depth_m = 4.0;
  // No reading where the angle between the surface normal and the ray exceeds this.
  // Default: 78 degrees. >= 90 disables.
  double max_incidence_deg = 78.0;
  // No reading on either side of a depth discontinuity: a pixel whose 4-neighbour differs
  // in depth by more than edge_jump_rel * (the nearer depth), or has no depth. Default: 0.04.
  // 0 disables.
  double edge_jump_rel = 0.04;
  // Colour noise per channel, in 8-bit levels (standard deviation; a triangular
  // distribution bounded by about 2.3 sigma). Default: 2.0. 0 disables; at most 6.5.
  double rgb_sigma = 2.0;
};

// A 64-bit seed for frame `frame` of a run seeded with `run_seed` (splitmix64 of both).
uint64_t FrameSeed(uint64_t run_seed, uint64_t frame);

// Rewrites out.depth16 from out.depth_m with the noise model, and adds colour noise to
// out.rgb8 (out.depth_m, out.cos_incidence and out.label keep the ideal frame, so the call
// may be repeated with another seed). `camera` must be the one the frame was rendered with.
// Random words come from one xoshiro256** seeded from `seed`, row by row: ceil(W / 4) words
// for the depth (16 bits a pixel), then ceil(3 W / 8) for the colour (a byte a channel), so
// a pixel's noise depends on its position only, not on the rest of the image. Uses
// out.noisy_z and out.noise_bits as scratch. [any thread; `out` not shared during the call]
void ApplyKinectNoise(RenderOutput& out, const CameraIntrinsics& camera, uint64_t seed,
                      const NoiseConfig& config = {});

// The standard normal sample the noise model draws from the 12-bit value `bits` (0..4095):
// the 4096 equiprobable quantiles of N(0, 1), rescaled to unit variance. For tests.
float StandardNormalQuantile(uint32_t bits);

}  // namespace hrc::sim
