// sim/render/render_test.cc — Render and ApplyKinectNoise against geometry worked out by
// hand, against an independent brute-force ray caster in double written here (every ray
// against every primitive, face by face), and against the noise model's own figures
// (README.md, "Noise model").
#include "sim/render/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sim/render/example_scene.h"
#include "sim/render/kinect_noise.h"

namespace hrc::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
constexpr double kInfD = std::numeric_limits<double>::infinity();
constexpr std::array<float, 3> kGrey{0.6f, 0.6f, 0.6f};

// A camera with its centre on a pixel, so that the central ray is pixel (320, 240).
CameraIntrinsics Centred() { return {640, 480, 525, 525, 320, 240}; }

// Straight down from `height` above the cell origin: image right = cell +x, down = cell -y.
Isometry3d Down(double height) {
  return LookAt(Vector3d(0, 0, height), Vector3d(0, 0, 0), Vector3d(0, 1, 0));
}

Isometry3d At(const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  T.translation() = t;
  return T;
}

size_t Px(const RenderOutput& o, int u, int v) { return size_t(v) * o.width + u; }

// ---- The reference: every ray against every primitive, in double, in the cell frame ----
// Plain structs rather than Eigen, so that the Debug + sanitizer build stays quick.

struct V {
  double x = 0, y = 0, z = 0;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
double Dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V Of(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

struct RefPrim {
  PrimitiveKind kind;
  V c, axis[3], half;  // centre, local axes in the cell frame, box half extents
  V a, b;              // capsule or cylinder axis endpoints
  double r = 0;
  uint16_t label = 0;
};

RefPrim ToRef(const Primitive& p) {
  RefPrim q;
  q.kind = p.kind;
  q.c = Of(p.pose.translation());
  for (int i = 0; i < 3; ++i) q.axis[i] = Of(p.pose.linear().col(i));
  q.half = Of(p.half_extents);
  q.r = p.radius;
  q.label = p.label;
  if (p.kind == PrimitiveKind::kCapsule) {
    q.a = Of(p.a), q.b = Of(p.b);
  } else if (p.kind == PrimitiveKind::kCylinder) {
    q.a = q.c - p.half_length * q.axis[2], q.b = q.c + p.half_length * q.axis[2];
  }
  return q;
}

double Smallest(double a, double b, double c, double near) {  // root of a t^2 + 2b t + c
  const double h = b * b - a * c;
  if (h < 0 || a == 0) return kInfD;
  const double t = (-b - std::sqrt(h)) / a;
  return t > near ? t : kInfD;  // else camera inside or surface behind: not seen
}

// Face by face: each of the six face planes, hit inside the face's rectangle.
double RefBox(const RefPrim& p, V o, V d, double near) {
  const double h[3] = {p.half.x, p.half.y, p.half.z};
  double lo[3], ld[3];
  for (int i = 0; i < 3; ++i) lo[i] = Dot(o - p.c, p.axis[i]), ld[i] = Dot(d, p.axis[i]);
  double best = kInfD;
  for (int axis = 0; axis < 3; ++axis) {
    for (double s : {-1.0, 1.0}) {
      if (ld[axis] == 0) continue;
      const double t = (s * h[axis] - lo[axis]) / ld[axis];
      if (t <= near || t >= best) continue;
      bool inside = true;
      for (int j = 0; j < 3; ++j) {
        if (j != axis && std::abs(lo[j] + t * ld[j]) > h[j]) inside = false;
      }
      if (inside) best = t;
    }
  }
  return best;
}

// Finite cylinder around a..b (side and, if `caps`, the two discs).
double RefTube(V a, V b, double r, bool caps, V o, V d, double near) {
  const double len = std::sqrt(Dot(b - a, b - a));
  const V w = (1 / len) * (b - a);
  const V oa = o - a;
  const V op = oa - Dot(oa, w) * w, dp = d - Dot(d, w) * w;
  double best = kInfD;
  const double t = Smallest(Dot(dp, dp), Dot(op, dp), Dot(op, op) - r * r, near);
  if (t < kInfD) {
    const double s = Dot(oa + t * d, w);
    if (s >= 0 && s <= len) best = t;
  }
  if (caps && Dot(d, w) != 0) {
    for (double s : {0.0, len}) {
      const double tc = (s - Dot(oa, w)) / Dot(d, w);
      const V q = oa + tc * d - s * w;
      if (tc > near && Dot(q, q) <= r * r) best = std::min(best, tc);
    }
  }
  return best;
}

double RefSphere(V c, double r, V o, V d, double near) {
  const V oc = o - c;
  return Smallest(Dot(d, d), Dot(oc, d), Dot(oc, oc) - r * r, near);
}

double RefHit(const RefPrim& p, V o, V d, double near) {
  switch (p.kind) {
    case PrimitiveKind::kBox:
      return RefBox(p, o, d, near);
    case PrimitiveKind::kCylinder:
      return RefTube(p.a, p.b, p.r, true, o, d, near);
    case PrimitiveKind::kCapsule:
      return std::min({RefTube(p.a, p.b, p.r, false, o, d, near), RefSphere(p.a, p.r, o, d, near),
                       RefSphere(p.b, p.r, o, d, near)});
    case PrimitiveKind::kSphere:
      return RefSphere(p.c, p.r, o, d, near);
    case PrimitiveKind::kPlane: {
      const V n = p.axis[2];
      if (Dot(n, d) == 0) return kInfD;
      const double t = Dot(n, p.c - o) / Dot(n, d);
      return t > near ? t : kInfD;
    }
  }
  return kInfD;
}

struct RefPixel {
  double z = kInfD, second = kInfD;
  uint16_t label = 0;
};

std::vector<RefPixel> Reference(const Scene& s, const CameraIntrinsics& c, const Isometry3d& T) {
  std::vector<RefPrim> prims;
  for (const Primitive& p : s.primitives) prims.push_back(ToRef(p));
  const V o = Of(T.translation()), ex = Of(T.linear().col(0)), ey = Of(T.linear().col(1)),
          ez = Of(T.linear().col(2));
  std::vector<RefPixel> out(size_t(c.width) * c.height);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const V d = ((u - c.cx) / c.fx) * ex + ((v - c.cy) / c.fy) * ey + ez;
      RefPixel& px = out[size_t(v) * c.width + u];
      for (const RefPrim& p : prims) {
        const double t = RefHit(p, o, d, kRenderNearM);
        if (t < px.z) {
          px.second = px.z, px.z = t, px.label = p.label;
        } else if (t < px.second) {
          px.second = t;
        }
      }
    }
  }
  return out;
}


Isometry3d HeadCamera() {
  return LookAt(Vector3d(0, -0.55, 1.75), Vector3d(0, 0.05, 0.72), Vector3d(0, 0, 1));
}

// ---------------------------------- Geometry ----------------------------------

TEST(RenderTest, FloorFromAboveIsOneMetreEverywhere) {
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  RenderOutput o;
  Render(s, CameraIntrinsics::KinectVga(), Down(1.0), o);
  ASSERT_EQ(o.width, 640);
  ASSERT_EQ(o.depth16.size(), 640u * 480u);
  for (size_t i = 0; i < o.depth16.size(); ++i) {
    ASSERT_EQ(o.depth16[i], 1000) << i;  // z of a frontal plane is the same on every ray
    ASSERT_EQ(o.label[i], 1) << i;
  }
  EXPECT_FLOAT_EQ(o.cos_incidence[Px(o, 320, 240)], 1.0f / std::sqrt(1 + 0.25f / 525 / 525 * 2));
}

TEST(RenderTest, TiltedFloorDepthMatchesHandGeometry) {
  // 45 degrees down from (0, -1, 1) towards the origin: the central ray meets the floor at the
  // origin, sqrt(2) m away. Off-centre, z = -h / (R d).z for the ray d = (x, y, 1).
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  const Isometry3d T = LookAt(Vector3d(0, -1, 1), Vector3d(0, 0, 0), Vector3d(0, 0, 1));
  RenderOutput o;
  const CameraIntrinsics c = Centred();
  Render(s, c, T, o);
  EXPECT_EQ(o.depth16[Px(o, 320, 240)], 1414);  // sqrt(2) = 1.41421
  // Row v: the ray's downward angle is 45 deg + atan((v - 240) / 525); the camera is
  // 1 m up, so the depth along the ray is 1 / sin(angle) and z = that * cos(atan(...)).
  for (int v : {0, 100, 239, 241, 300, 479}) {
    const double a = std::atan((v - 240) / 525.0);
    const double z = 1.0 / std::sin(M_PI / 4 + a) * std::cos(a);
    EXPECT_NEAR(o.depth16[Px(o, 320, v)], z * 1000, 0.5 + 1e-9) << v;
    EXPECT_NEAR(o.depth_m[Px(o, 320, v)], z, 2e-6) << v;
  }
}

TEST(RenderTest, BoxTopFaceAndOcclusion) {
  // Camera 1.5 m above the floor; a box with its top at 0.2 m centred under the camera, a
  // sphere of radius 5 cm centred 0.5 m up: the central pixel sees the sphere's top at
  // 1.5 - 0.55 = 0.95 m, the box top (1.3 m) around it, the floor (1.5 m) beyond.
  for (bool sphere_first : {false, true}) {
    Scene s;
    const Primitive floor = Primitive::Plane(Isometry3d::Identity(), kGrey, 1);
    const Primitive box = Primitive::Box(At({0, 0, 0.1}), {0.2, 0.15, 0.1}, kGrey, 2);
    const Primitive ball = Primitive::Sphere({0, 0, 0.5}, 0.05, kGrey, 3);
    if (sphere_first) {
      s.primitives = {ball, box, floor};
    } else {
      s.primitives = {floor, box, ball};
    }
    RenderOutput o;
    Render(s, Centred(), Down(1.5), o);
    EXPECT_EQ(o.depth16[Px(o, 320, 240)], 950);
    EXPECT_EQ(o.label[Px(o, 320, 240)], 3);
    // The box top spans x in +-0.2 m -> u = 320 +- 525 * 0.2 / 1.3 = 320 +- 80.8.
    EXPECT_EQ(o.depth16[Px(o, 320 + 80, 240)], 1300);
    EXPECT_EQ(o.label[Px(o, 320 + 80, 240)], 2);
    EXPECT_EQ(o.depth16[Px(o, 320 + 81, 240)], 1500);
    EXPECT_EQ(o.label[Px(o, 320 + 81, 240)], 1);
    // y in +-0.15 m -> v = 240 -+ 60.6; image down is cell -y.
    EXPECT_EQ(o.label[Px(o, 320, 240 - 60)], 2);
    EXPECT_EQ(o.label[Px(o, 320, 240 - 61)], 1);
    // Beside the sphere (seen from its centre 1 m away: tan(asin(0.05)) * 525 = 26.3 px)
    // but on the box.
    EXPECT_EQ(o.label[Px(o, 320 + 26, 240)], 3);
    EXPECT_EQ(o.label[Px(o, 320 + 27, 240)], 2);
    EXPECT_EQ(o.depth16[Px(o, 320 + 27, 240)], 1300);
  }
}

TEST(RenderTest, OutsideTheFrustumOrBehindRendersNothing) {
  Scene s;
  s.background_rgb = {1, 2, 3};
  s.primitives.push_back(Primitive::Box(At({0, 0, 2.5}), {0.2, 0.2, 0.2}, kGrey, 5));  // behind
  s.primitives.push_back(Primitive::Box(At({3.0, 0, 0}), {0.2, 0.2, 0.2}, kGrey, 6));  // aside
  s.primitives.push_back(Primitive::Sphere({0, 0, 1.505}, 0.1, kGrey, 7));  // camera inside
  s.primitives.push_back(Primitive::Capsule({0, 0, 1.6}, {0.0, 0.3, 1.52}, 0.03, kGrey, 8));
  RenderOutput o;
  Render(s, CameraIntrinsics::KinectVga(), Down(1.5), o);
  for (size_t i = 0; i < o.label.size(); ++i) {
    ASSERT_EQ(o.label[i], 0) << i;
    ASSERT_EQ(o.depth16[i], 0) << i;
    ASSERT_EQ(o.rgb8[3 * i + 2], 3) << i;
  }
}

TEST(RenderTest, FastPathEqualsBruteForceReference) {
  const Scene s = ExampleTableCell();
  for (const CameraIntrinsics& c :
       {CameraIntrinsics::KinectVga(), CameraIntrinsics::KinectQvga()}) {
    for (int view = 0; view < 2; ++view) {
      // The head camera, and one low and close beside the arm so that primitives straddle
      // the near plane and leave the frustum.
      const Isometry3d T = view == 0 ? HeadCamera()
                                     : LookAt(Vector3d(0.55, -0.2, 1.0), Vector3d(-0.3, 0.3, 0.7),
                                              Vector3d(0, 0, 1));
      RenderOutput o;
      Render(s, c, T, o);
      const std::vector<RefPixel> ref = Reference(s, c, T);
      int depth_off = 0, label_off = 0, labels_checked = 0, seen = 0;
      size_t first_off = 0;
      for (size_t i = 0; i < ref.size(); ++i) {
        const int want = ref[i].z < 65.5 ? int(std::lround(ref[i].z * 1000)) : 0;
        if (std::abs(int(o.depth16[i]) - want) > 1 && depth_off++ == 0) first_off = i;
        if (ref[i].z == kInfD || ref[i].second - ref[i].z > 0.002) {  // a clear winner
          ++labels_checked;
          label_off += o.label[i] != ref[i].label;
        }
        seen += o.label[i] > 3;
      }
      EXPECT_EQ(depth_off, 0) << "view " << view << " " << c.width << "x" << c.height
                              << ", first at pixel " << first_off % c.width << ","
                              << first_off / c.width << ": " << o.depth16[first_off] << " mm, "
                              << "reference " << ref[first_off].z * 1000 << " mm";
      EXPECT_EQ(label_off, 0) << "view " << view;
      EXPECT_GT(labels_checked, c.width * c.height * 95 / 100);
      EXPECT_GT(seen, c.width * c.height / 50);  // the cell's bodies are in view
    }
  }
}

TEST(RenderTest, PrimitivesAcrossTheNearPlaneMatchReference) {
  // From behind the camera (1.5 m up, looking down) to in front of it: their bounding boxes
  // are clipped at the near plane before projection; the visible parts must all be drawn.
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  s.primitives.push_back(Primitive::Capsule({0.05, 0, 1.7}, {0.1, 0.05, 1.0}, 0.03, kGrey, 2));
  s.primitives.push_back(Primitive::Box(At({-0.12, 0.05, 1.45}), {0.03, 0.03, 0.3}, kGrey, 3));
  s.primitives.push_back(Primitive::Sphere({0.0, -0.05, 1.35}, 0.12, kGrey, 4));
  const CameraIntrinsics c = CameraIntrinsics::KinectQvga();
  RenderOutput o;
  Render(s, c, Down(1.5), o);
  const std::vector<RefPixel> ref = Reference(s, c, Down(1.5));
  int off = 0, seen[5] = {0, 0, 0, 0, 0};
  for (size_t i = 0; i < ref.size(); ++i) {
    const int want = ref[i].z < 65.5 ? int(std::lround(ref[i].z * 1000)) : 0;
    off += std::abs(int(o.depth16[i]) - want) > 1;
    ++seen[o.label[i]];
  }
  EXPECT_EQ(off, 0);
  EXPECT_GT(seen[2], 500);  // each is in view
  EXPECT_GT(seen[3], 500);
  EXPECT_GT(seen[4], 500);
}

// ---------------------------------- Shading ----------------------------------

TEST(RenderTest, GloveBrightnessFollowsOrientation) {
  // A green capsule "glove" along cell x, 1 m under the camera. Its top faces +z: shade =
  // 0.25 + 0.75 * (n . L) with L = (0.3, -0.4, 1) / sqrt(1.25) -> 0.9208; green 0.7 ->
  // 0.6446 * 255 = 164.4. Its +y flank (image up) faces away from the light: ambient only.
  Scene s;
  s.primitives.push_back(
      Primitive::Capsule({-0.1, 0, 0.5}, {0.1, 0, 0.5}, 0.04, {0.2f, 0.7f, 0.3f}, 9));
  RenderOutput o;
  Render(s, Centred(), Down(1.5), o);
  const size_t top = Px(o, 320, 240);
  ASSERT_EQ(o.label[top], 9);
  EXPECT_EQ(o.rgb8[3 * top + 1], 164);
  EXPECT_EQ(o.rgb8[3 * top + 0], 47);  // 0.2 * 0.9208 * 255 = 46.96
  // The capsule's image spans v = 240 -+ 525 * 0.04 / 1.0 = 21 px; v = 220 is on the +y flank,
  // where n . L = 0.4 * sin(72 deg) * -1 + cos(72 deg) = -0.071 -> 0: shade 0.25.
  const size_t flank = Px(o, 320, 220);
  ASSERT_EQ(o.label[flank], 9);
  EXPECT_NEAR(o.rgb8[3 * flank + 1], 0.7 * 0.25 * 255, 1.0);
  EXPECT_LT(o.rgb8[3 * flank + 1] + 80, o.rgb8[3 * top + 1]);
  // The hue does not change with brightness (Lambert scales every channel alike).
  const double r_top = double(o.rgb8[3 * top + 0]) / o.rgb8[3 * top + 1];
  const double r_flank = double(o.rgb8[3 * flank + 0]) / o.rgb8[3 * flank + 1];
  EXPECT_NEAR(r_top, r_flank, 0.03);
  // Turned 90 degrees about z, the glove's flank is at image right and lit.
  s.primitives[0] = Primitive::Capsule({0, -0.1, 0.5}, {0, 0.1, 0.5}, 0.04, {0.2f, 0.7f, 0.3f}, 9);
  Render(s, Centred(), Down(1.5), o);
  EXPECT_GT(o.rgb8[3 * Px(o, 340, 240) + 1], o.rgb8[3 * Px(o, 300, 240) + 1] + 20);
}

// ---------------------------------- Noise ----------------------------------

struct PatchStats {
  double mean_mm = 0, std_mm = 0;
  int zeros = 0;
};

PatchStats Patch(const RenderOutput& o, int u0, int v0, int n) {
  PatchStats s;
  double sum = 0, sum2 = 0;
  int count = 0;
  for (int v = v0; v < v0 + n; ++v) {
    for (int u = u0; u < u0 + n; ++u) {
      const double d = o.depth16[Px(o, u, v)];
      if (d == 0) {
        ++s.zeros;
        continue;
      }
      sum += d, sum2 += d * d, ++count;
    }
  }
  s.mean_mm = sum / count;
  s.std_mm = std::sqrt(sum2 / count - s.mean_mm * s.mean_mm);
  return s;
}

TEST(KinectNoiseTest, FlatPatchMeanAndStdMatchTheModel) {
  // Expected std: axial 1.5 mm * z^2, quantisation step z^2 / (580 * 0.075 * 8) m over
  // sqrt(12), 1 mm rounding over sqrt(12): 1.738 mm at 1 m, 6.862 mm at 2 m.
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  for (double z : {1.0, 2.0}) {
    RenderOutput o;
    Render(s, CameraIntrinsics::KinectVga(), Down(z), o);
    ApplyKinectNoise(o, CameraIntrinsics::KinectVga(), 1234);
    const double axial = 1.5 * z * z, step = z * z / 348.0 * 1000;
    const double want = std::sqrt(axial * axial + step * step / 12 + 1.0 / 12);
    const PatchStats p = Patch(o, 170, 90, 300);
    EXPECT_EQ(p.zeros, 0) << z;
    EXPECT_NEAR(p.mean_mm, z * 1000, 0.01 * want * 300) << z;  // within 0.15 mm at 1 m
    EXPECT_NEAR(p.std_mm, want, 0.2 * want) << z;
    // With quantisation off, the std is the axial sigma alone (and the 1 mm rounding).
    NoiseConfig c;
    c.disparity_subpixel = 0;
    ApplyKinectNoise(o, CameraIntrinsics::KinectVga(), 99, c);
    const PatchStats q = Patch(o, 170, 90, 300);
    const double want_axial = std::sqrt(axial * axial + 1.0 / 12);
    EXPECT_NEAR(q.std_mm, want_axial, 0.05 * want_axial) << z;
    EXPECT_NEAR(q.mean_mm, z * 1000, 0.05 * want_axial) << z;
  }
}

TEST(KinectNoiseTest, QuantisedDepthsLieOnDisparitySteps) {
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  RenderOutput o;
  Render(s, CameraIntrinsics::KinectVga(), Down(2.0), o);
  NoiseConfig c;
  c.axial_sigma_per_m2 = 0;
  ApplyKinectNoise(o, CameraIntrinsics::KinectVga(), 5, c);
  // 2 m -> disparity 348 / 2 = 174 steps exactly -> 2000 mm; with noise every reading is
  // 348 / q for an integer q, rounded to mm.
  EXPECT_EQ(o.depth16[Px(o, 320, 240)], 2000);
  ApplyKinectNoise(o, CameraIntrinsics::KinectVga(), 5);
  for (size_t i = 0; i < o.depth16.size(); i += 97) {
    const double mm = o.depth16[i];
    const double q = std::round(348.0 / (mm / 1000));
    EXPECT_NEAR(mm, 348.0 / q * 1000, 0.5 + 1e-3) << i;
  }
}

TEST(KinectNoiseTest, GrazingAndEdgeDropout) {
  // A box on the floor seen from 1.5 m: readings vanish on both sides of its outline and
  // nowhere in the interior of the (frontal) faces.
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  s.primitives.push_back(Primitive::Box(At({0, 0, 0.1}), {0.2, 0.15, 0.1}, kGrey, 2));
  RenderOutput o;
  Render(s, CameraIntrinsics::KinectVga(), Down(1.5), o);
  const std::vector<uint16_t> label = o.label;
  ApplyKinectNoise(o, CameraIntrinsics::KinectVga(), 7);
  int edge_pairs = 0, interior = 0;
  for (int v = 2; v < 478; ++v) {
    for (int u = 2; u < 638; ++u) {
      const size_t i = Px(o, u, v);
      if (label[i] != label[i + 1]) {
        ++edge_pairs;
        EXPECT_EQ(o.depth16[i], 0) << u << "," << v;
        EXPECT_EQ(o.depth16[i + 1], 0) << u << "," << v;
      }
      bool near_edge = false;
      for (int dv = -2; dv <= 2; ++dv) {
        for (int du = -2; du <= 2; ++du) near_edge |= label[Px(o, u + du, v + dv)] != label[i];
      }
      if (!near_edge) {
        ++interior;
        EXPECT_NE(o.depth16[i], 0) << u << "," << v;
      }
    }
  }
  EXPECT_GT(edge_pairs, 200);
  EXPECT_GT(interior, 250000);

  // The floor seen from 0.5 m up, looking 3 m ahead: the incidence angle is 90 deg minus the
  // ray's downward angle. Beyond 80 deg: no reading; below 75 deg: a reading (within range).
  Scene f;
  f.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  const Isometry3d T = LookAt(Vector3d(0, 0, 0.5), Vector3d(0, 3, 0), Vector3d(0, 0, 1));
  const CameraIntrinsics c = CameraIntrinsics::KinectVga();
  Render(f, c, T, o);
  ApplyKinectNoise(o, c, 8);
  int grazing = 0, frontal = 0;
  for (int v = 0; v < 480; v += 3) {
    for (int u = 0; u < 640; u += 5) {
      const Vector3d d = T.linear() * Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1);
      if (d.z() >= 0) continue;
      const double z = -0.5 / d.z();  // camera z of the floor point
      const double incidence = std::acos(-d.z() / d.norm()) * 180 / M_PI;
      if (z > 3.8 || z < 0.45) continue;
      if (incidence > 80) {
        ++grazing;
        EXPECT_EQ(o.depth16[Px(o, u, v)], 0) << u << "," << v;
      } else if (incidence < 75) {
        ++frontal;
        EXPECT_NEAR(o.depth16[Px(o, u, v)], z * 1000, 6 * (1.5 * z * z + z * z / 0.348))
            << u << "," << v;
      }
    }
  }
  EXPECT_GT(grazing, 100);
  EXPECT_GT(frontal, 1000);
}

TEST(KinectNoiseTest, OutOfRangeIsZero) {
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  RenderOutput o;
  for (double h : {0.3, 4.5}) {
    Render(s, CameraIntrinsics::KinectQvga(), Down(h), o);
    ApplyKinectNoise(o, CameraIntrinsics::KinectQvga(), 3);
    for (uint16_t d : o.depth16) ASSERT_EQ(d, 0) << h;
  }
}

TEST(KinectNoiseTest, SameSeedSameBytesOtherSeedOtherBytes) {
  const Scene s = ExampleTableCell();
  RenderOutput a, b;
  Render(s, CameraIntrinsics::KinectVga(), HeadCamera(), a);
  Render(s, CameraIntrinsics::KinectVga(), HeadCamera(), b);
  EXPECT_EQ(a.rgb8, b.rgb8);
  EXPECT_EQ(a.depth16, b.depth16);
  const std::vector<uint8_t> clean_rgb = a.rgb8;
  const uint64_t seed = FrameSeed(42, 7);
  ApplyKinectNoise(a, CameraIntrinsics::KinectVga(), seed);
  ApplyKinectNoise(b, CameraIntrinsics::KinectVga(), seed);
  EXPECT_EQ(a.rgb8, b.rgb8);
  EXPECT_EQ(a.depth16, b.depth16);
  EXPECT_NE(a.rgb8, clean_rgb);
  Render(s, CameraIntrinsics::KinectVga(), HeadCamera(), b);
  ApplyKinectNoise(b, CameraIntrinsics::KinectVga(), FrameSeed(42, 8));
  EXPECT_NE(a.rgb8, b.rgb8);
  EXPECT_NE(a.depth16, b.depth16);
  EXPECT_NE(FrameSeed(42, 7), FrameSeed(43, 7));
}

TEST(KinectNoiseTest, ColourNoiseIsSmallAndCentred) {
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), {0.5f, 0.5f, 0.5f}, 1));
  RenderOutput o;
  Render(s, CameraIntrinsics::KinectQvga(), Down(1.0), o);
  const std::vector<uint8_t> clean = o.rgb8;
  ApplyKinectNoise(o, CameraIntrinsics::KinectQvga(), 11);
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    const double d = double(o.rgb8[i]) - clean[i];
    sum += d, sum2 += d * d;
  }
  const double n = double(clean.size());
  EXPECT_NEAR(sum / n, 0, 0.05);
  EXPECT_NEAR(std::sqrt(sum2 / n), 2.0, 0.15);  // NoiseConfig::rgb_sigma (the fixed-point
                                                // scale rounds it to 2.05 levels)
}

TEST(KinectNoiseTest, NormalTableQuantiles) {
  double sum = 0, sum2 = 0;
  for (uint32_t i = 0; i < 4096; ++i) {
    const double x = StandardNormalQuantile(i);
    sum += x, sum2 += x * x;
    if (i > 0) {
      ASSERT_LT(StandardNormalQuantile(i - 1), x);
    }
  }
  EXPECT_NEAR(sum / 4096, 0, 1e-6);
  EXPECT_NEAR(sum2 / 4096, 1, 1e-5);
  // Phi^-1((i + 0.5) / 4096) (Python statistics.NormalDist), times the unit-variance
  // rescaling of ~1.0007.
  EXPECT_NEAR(StandardNormalQuantile(3072), 0.674874, 0.002);
  EXPECT_NEAR(StandardNormalQuantile(4095), 3.668329, 0.01);
}

// ---------------------------------- QVGA ----------------------------------

TEST(RenderTest, QvgaWorks) {
  Scene s;
  s.primitives.push_back(Primitive::Plane(Isometry3d::Identity(), kGrey, 1));
  s.primitives.push_back(Primitive::Box(At({0, 0, 0.1}), {0.2, 0.15, 0.1}, kGrey, 2));
  RenderOutput o;
  const CameraIntrinsics c = CameraIntrinsics::KinectQvga();
  Render(s, c, Down(1.5), o);
  ASSERT_EQ(o.width, 320);
  ASSERT_EQ(o.height, 240);
  ASSERT_EQ(o.rgb8.size(), 320u * 240 * 3);
  // Box half width 0.2 m at 1.3 m: 262.5 * 0.2 / 1.3 = 40.4 px from u = 159.5.
  EXPECT_EQ(o.depth16[Px(o, 160 + 39, 120)], 1300);
  EXPECT_EQ(o.label[Px(o, 160 + 39, 120)], 2);
  EXPECT_EQ(o.depth16[Px(o, 160 + 41, 120)], 1500);
  EXPECT_EQ(o.label[Px(o, 160 + 41, 120)], 1);
  // The same buffers are reused for another VGA frame and back.
  Render(s, CameraIntrinsics::KinectVga(), Down(1.5), o);
  EXPECT_EQ(o.depth16.size(), 640u * 480);
  Render(s, c, Down(1.5), o);
  EXPECT_EQ(o.depth16.size(), 320u * 240);
  ApplyKinectNoise(o, c, 1);
  EXPECT_NE(o.depth16[Px(o, 100, 200)], 0);
}

}  // namespace
}  // namespace hrc::sim
