// sim/render/render.cc — the ray caster behind Render (sim/render/render.h): per-primitive
// screen rectangles into a float z-buffer, then one shading pass. All per-pixel arithmetic
// is float +, -, *, /, sqrt, min and max only (IEEE, correctly rounded; the build forbids
// FMA contraction), so the bytes are the same on every machine and whether or not the
// compiler vectorises a loop. See sim/render/README.md.
#include "sim/render/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hrc::sim {

Primitive Primitive::Box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half_extents,
                         std::array<float, 3> albedo, uint16_t label) {
  Primitive p;
  p.kind = PrimitiveKind::kBox;
  p.pose = pose;
  p.half_extents = half_extents;
  p.albedo = albedo;
  p.label = label;
  return p;
}

Primitive Primitive::Cylinder(const Eigen::Isometry3d& pose, double radius, double half_length,
                              std::array<float, 3> albedo, uint16_t label) {
  Primitive p;
  p.kind = PrimitiveKind::kCylinder;
  p.pose = pose;
  p.radius = radius;
  p.half_length = half_length;
  p.albedo = albedo;
  p.label = label;
  return p;
}

Primitive Primitive::Capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                             std::array<float, 3> albedo, uint16_t label) {
  Primitive p;
  p.kind = PrimitiveKind::kCapsule;
  p.a = a;
  p.b = b;
  p.radius = radius;
  p.albedo = albedo;
  p.label = label;
  return p;
}

Primitive Primitive::Sphere(const Eigen::Vector3d& centre, double radius,
                            std::array<float, 3> albedo, uint16_t label) {
  Primitive p;
  p.kind = PrimitiveKind::kSphere;
  p.pose = Eigen::Isometry3d::Identity();
  p.pose.translation() = centre;
  p.radius = radius;
  p.albedo = albedo;
  p.label = label;
  return p;
}

Primitive Primitive::Plane(const Eigen::Isometry3d& pose, std::array<float, 3> albedo,
                           uint16_t label) {
  Primitive p;
  p.kind = PrimitiveKind::kPlane;
  p.pose = pose;
  p.albedo = albedo;
  p.label = label;
  return p;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                // image down
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

namespace {

using render_internal::CameraPrimitive;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNear = kRenderNearM;

// Ray direction (x, y, 1) in the primitive's local frame.
struct Dir {
  float x, y, z;
};
inline Dir Local(const CameraPrimitive& P, float x, float y) {
  return {P.m[0] * x + P.m[1] * y + P.m[2], P.m[3] * x + P.m[4] * y + P.m[5],
          P.m[6] * x + P.m[7] * y + P.m[8]};
}

// Each returns the ray parameter t of the first hit in front of the near plane, which is the
// camera z of the hit because the ray is (x, y, 1); +inf on a miss. Branch-free, and every
// condition a float select of its own (GCC 12 turns `a & b ? x : y` into a branch), so that
// the row loops vectorise; a NaN from a degenerate ray fails every comparison and misses.
inline float HitBox(const CameraPrimitive& P, float x, float y) {
  const Dir d = Local(P, x, y);
  const float ix = 1.0f / d.x, iy = 1.0f / d.y, iz = 1.0f / d.z;
  const float ax = (-P.h[0] - P.o[0]) * ix, bx = (P.h[0] - P.o[0]) * ix;
  const float ay = (-P.h[1] - P.o[1]) * iy, by = (P.h[1] - P.o[1]) * iy;
  const float az = (-P.h[2] - P.o[2]) * iz, bz = (P.h[2] - P.o[2]) * iz;
  const float tmin = std::max(std::max(std::min(ax, bx), std::min(ay, by)), std::min(az, bz));
  const float tmax = std::min(std::min(std::max(ax, bx), std::max(ay, by)), std::max(az, bz));
  const float t = tmin > kNear ? tmin : kInf;
  return tmin <= tmax ? t : kInf;
}

inline float HitCylinder(const CameraPrimitive& P, float x, float y) {
  const Dir d = Local(P, x, y);
  const float r = P.r, hz = P.h[2];
  const float a = d.x * d.x + d.y * d.y;
  const float b = P.o[0] * d.x + P.o[1] * d.y;
  // b^2 - a c written as a r^2 - (o x d)^2: no cancellation near the silhouette.
  const float cross = P.o[0] * d.y - P.o[1] * d.x;
  const float disc = a * r * r - cross * cross;
  const float ts = (-b - std::sqrt(std::fabs(disc))) / a;
  const float zs = P.o[2] + ts * d.z;
  float t_side = ts > kNear ? ts : kInf;
  t_side = disc >= 0 ? t_side : kInf;
  t_side = zs <= hz ? t_side : kInf;
  t_side = zs >= -hz ? t_side : kInf;
  const float iz = 1.0f / d.z;
  const float t1 = (hz - P.o[2]) * iz, t2 = (-hz - P.o[2]) * iz;
  const float tc = std::min(t1, t2);  // the cap the ray enters
  const float cx = P.o[0] + tc * d.x, cy = P.o[1] + tc * d.y;
  float t_cap = tc > kNear ? tc : kInf;
  t_cap = cx * cx + cy * cy <= r * r ? t_cap : kInf;
  return std::min(t_side, t_cap);
}

inline float HitSphereAt(float dx, float dy, float dd, float ox, float oy, float oz, float r) {
  // |o + t d|^2 = r^2 with o = camera centre - sphere centre; the discriminant b^2 - dd c
  // written as dd r^2 - |o x d|^2, which keeps its precision near the silhouette.
  const float b = ox * dx + oy * dy + oz;
  const float cx = oy - oz * dy, cy = oz * dx - ox, cz = ox * dy - oy * dx;
  const float h = dd * r * r - (cx * cx + cy * cy + cz * cz);
  const float t = (-b - std::sqrt(std::fabs(h))) / dd;
  const float hit = t > kNear ? t : kInf;
  return h >= 0 ? hit : kInf;
}

inline float HitSphere(const CameraPrimitive& P, float x, float y) {
  const float dd = x * x + y * y + 1.0f;
  return HitSphereAt(x, y, dd, -P.pa[0], -P.pa[1], -P.pa[2], P.r);
}

inline float HitCapsule(const CameraPrimitive& P, float x, float y) {
  // The capsule is the union of the tube between a and b (the side of a cylinder around the
  // unit axis w) and the spheres at a and b; its first hit is the nearest of theirs.
  const float dd = x * x + y * y + 1.0f;
  const float dw = P.w[0] * x + P.w[1] * y + P.w[2];
  const float px = x - dw * P.w[0], py = y - dw * P.w[1], pz = 1.0f - dw * P.w[2];
  const float a = px * px + py * py + pz * pz;
  const float b = P.op[0] * px + P.op[1] * py + P.op[2] * pz;
  const float cx = P.op[1] * pz - P.op[2] * py, cy = P.op[2] * px - P.op[0] * pz,
              cz = P.op[0] * py - P.op[1] * px;
  const float disc = a * P.r * P.r - (cx * cx + cy * cy + cz * cz);
  const float t = (-b - std::sqrt(std::fabs(disc))) / a;
  const float s = P.ow + t * dw;  // axial coordinate of the hit, 0 at a, len at b
  float tube = t > kNear ? t : kInf;
  tube = s > 0 ? tube : kInf;
  tube = s < P.len ? tube : kInf;
  tube = disc >= 0 ? tube : kInf;
  const float at_a = HitSphereAt(x, y, dd, -P.pa[0], -P.pa[1], -P.pa[2], P.r);
  const float at_b =
      HitSphereAt(x, y, dd, -P.pa[0] - P.ba[0], -P.pa[1] - P.ba[1], -P.pa[2] - P.ba[2], P.r);
  return std::min(tube, std::min(at_a, at_b));
}

inline float HitPlane(const CameraPrimitive& P, float x, float y) {
  const float dz = P.m[6] * x + P.m[7] * y + P.m[8];
  const float t = -P.o[2] / dz;
  return t > kNear ? t : kInf;
}

template <float (*Hit)(const CameraPrimitive&, float, float)>
void Raster(const CameraPrimitive& prim, int32_t k, RenderOutput& out) {
  // A local copy and restrict pointers: the stores below cannot alias the primitive, so the
  // compiler keeps it in registers and vectorises the row.
  const CameraPrimitive P = prim;
  const int u0 = P.u0, u1 = P.u1, W = out.width;
  const float* __restrict xs = out.ray_x.data();
  for (int v = P.v0; v <= P.v1; ++v) {
    const float y = out.ray_y[v];
    float* __restrict zb = out.depth_m.data() + size_t(v) * W;
    int32_t* __restrict id = out.hit.data() + size_t(v) * W;
    for (int u = u0; u <= u1; ++u) {
      const float t = Hit(P, xs[u], y);
      const float old = zb[u];
      // A mask rather than a select: GCC 12 vectorises this form only.
      const int32_t win = -static_cast<int32_t>(t < old);
      zb[u] = t < old ? t : old;
      id[u] = (k & win) | (id[u] & ~win);
    }
  }
}

// Camera-frame data and screen rectangle of one primitive.
CameraPrimitive Prepare(const Primitive& p, const Eigen::Isometry3d& T_camera_cell,
                        const CameraIntrinsics& cam) {
  CameraPrimitive P;
  P.kind = static_cast<int>(p.kind);
  P.label = p.label;
  for (int i = 0; i < 3; ++i) P.albedo[i] = p.albedo[i];
  const Eigen::Isometry3d T_cam_local = T_camera_cell * p.pose;
  const Eigen::Matrix3d M = T_cam_local.linear().transpose();  // local-from-camera
  const Eigen::Vector3d o = -(M * T_cam_local.translation());
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) P.m[3 * i + j] = static_cast<float>(M(i, j));
    P.o[i] = static_cast<float>(o[i]);
  }
  // Corners of a box bounding the primitive, in the camera frame.
  Eigen::Vector3d lo, hi;
  Eigen::Vector3d corner[8];  // fixed size: no allocation per frame
  int nc = 0;
  auto local_box = [&](const Eigen::Vector3d& half) {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d q((c & 1) ? half.x() : -half.x(), (c & 2) ? half.y() : -half.y(),
                              (c & 4) ? half.z() : -half.z());
      corner[nc++] = T_cam_local * q;
    }
  };
  auto camera_box = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
    lo = a.cwiseMin(b).array() - r;
    hi = a.cwiseMax(b).array() + r;
    for (int c = 0; c < 8; ++c) {
      corner[nc++] = Eigen::Vector3d((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                                     (c & 4) ? hi.z() : lo.z());
    }
  };
  bool whole_screen = false;
  switch (p.kind) {
    case PrimitiveKind::kBox:
      for (int i = 0; i < 3; ++i) {
        P.h[i] = static_cast<float>(p.half_extents[i]);
        P.inv_h[i] = 1.0f / P.h[i];
      }
      local_box(p.half_extents);
      break;
    case PrimitiveKind::kCylinder:
      P.r = static_cast<float>(p.radius);
      P.h[0] = P.h[1] = P.r;
      P.h[2] = static_cast<float>(p.half_length);
      local_box(Eigen::Vector3d(p.radius, p.radius, p.half_length));
      break;
    case PrimitiveKind::kCapsule: {
      const Eigen::Vector3d a = T_camera_cell * p.a, b = T_camera_cell * p.b;
      P.r = static_cast<float>(p.radius);
      for (int i = 0; i < 3; ++i) {
        P.pa[i] = static_cast<float>(a[i]);
        P.ba[i] = static_cast<float>(b[i]) - P.pa[i];
      }
      P.baba = P.ba[0] * P.ba[0] + P.ba[1] * P.ba[1] + P.ba[2] * P.ba[2];
      const Eigen::Vector3d w = (b - a).normalized(), oa = -a;
      const double ow = oa.dot(w);
      const Eigen::Vector3d op = oa - ow * w;
      for (int i = 0; i < 3; ++i) {
        P.w[i] = static_cast<float>(w[i]);
        P.op[i] = static_cast<float>(op[i]);
      }
      P.ow = static_cast<float>(ow);
      P.len = static_cast<float>((b - a).norm());
      if (!(P.len > 1e-6f)) P.kind = static_cast<int>(PrimitiveKind::kSphere), P.baba = 0;
      camera_box(a, b, p.radius);
      break;
    }
    case PrimitiveKind::kSphere: {
      const Eigen::Vector3d c = T_camera_cell * p.pose.translation();
      P.r = static_cast<float>(p.radius);
      for (int i = 0; i < 3; ++i) P.pa[i] = static_cast<float>(c[i]);
      camera_box(c, c, p.radius);
      break;
    }
    case PrimitiveKind::kPlane:
      whole_screen = true;
      break;
  }
  const int W = cam.width, H = cam.height;
  if (whole_screen) {
    P.u0 = 0, P.u1 = W - 1, P.v0 = 0, P.v1 = H - 1;
    return P;
  }
  // The bounding box clipped to z >= near: its corners in front, and where its 12 edges
  // (corner pairs differing in one index bit) cross the near plane. Their projections
  // bound the primitive's image.
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  int points = 0;
  auto project = [&](const Eigen::Vector3d& c) {
    const double u = cam.fx * c.x() / c.z() + cam.cx, v = cam.fy * c.y() / c.z() + cam.cy;
    umin = std::min(umin, u), umax = std::max(umax, u);
    vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    ++points;
  };
  const double near = kNear;
  for (int c = 0; c < nc; ++c) {
    if (corner[c].z() >= near) project(corner[c]);
    for (int bit = 1; bit < 8; bit <<= 1) {
      if (c & bit) continue;
      const Eigen::Vector3d &p0 = corner[c], &p1 = corner[c | bit];
      if ((p0.z() < near) != (p1.z() < near)) {
        const double f = (near - p0.z()) / (p1.z() - p0.z());
        project(p0 + f * (p1 - p0));
      }
    }
  }
  if (points == 0) return P;  // wholly behind the near plane: empty rectangle
  // Pixel centres are at integer (u, v); widen by one for the float/double difference.
  auto clampi = [](double x, int lo_i, int hi_i) {
    return static_cast<int>(std::clamp(x, double(lo_i), double(hi_i)));
  };
  if (umax < -1 || vmax < -1 || umin > W || vmin > H) return P;
  P.u0 = clampi(std::floor(umin) - 1, 0, W - 1);
  P.u1 = clampi(std::ceil(umax) + 1, 0, W - 1);
  P.v0 = clampi(std::floor(vmin) - 1, 0, H - 1);
  P.v1 = clampi(std::ceil(vmax) + 1, 0, H - 1);
  return P;
}

// Unit surface normal (camera frame) of primitive P at camera point q = z * (x, y, 1).
inline void Normal(const CameraPrimitive& P, float x, float y, float z, float n[3]) {
  auto from_local = [&](float lx, float ly, float lz) {  // n = m^T * local
    n[0] = P.m[0] * lx + P.m[3] * ly + P.m[6] * lz;
    n[1] = P.m[1] * lx + P.m[4] * ly + P.m[7] * lz;
    n[2] = P.m[2] * lx + P.m[5] * ly + P.m[8] * lz;
  };
  switch (static_cast<PrimitiveKind>(P.kind)) {
    case PrimitiveKind::kBox: {
      const Dir d = Local(P, x, y);
      const float q[3] = {P.o[0] + z * d.x, P.o[1] + z * d.y, P.o[2] + z * d.z};
      int best = 0;
      float best_e = -kInf;
      for (int i = 0; i < 3; ++i) {
        const float e = std::fabs(q[i]) / P.h[i];
        if (e > best_e) best_e = e, best = i;
      }
      const float s = q[best] < 0 ? -1.0f : 1.0f;
      from_local(best == 0 ? s : 0.0f, best == 1 ? s : 0.0f, best == 2 ? s : 0.0f);
      return;
    }
    case PrimitiveKind::kCylinder: {
      const Dir d = Local(P, x, y);
      const float q[3] = {P.o[0] + z * d.x, P.o[1] + z * d.y, P.o[2] + z * d.z};
      const float rho = std::sqrt(q[0] * q[0] + q[1] * q[1]);
      if (std::fabs(std::fabs(q[2]) - P.h[2]) < std::fabs(rho - P.r) || rho == 0) {
        from_local(0, 0, q[2] < 0 ? -1.0f : 1.0f);
      } else {
        from_local(q[0] / rho, q[1] / rho, 0);
      }
      return;
    }
    case PrimitiveKind::kCapsule:
    case PrimitiveKind::kSphere: {
      const float q[3] = {z * x - P.pa[0], z * y - P.pa[1], z - P.pa[2]};
      float s = 0;
      if (P.baba > 0) {
        s = (q[0] * P.ba[0] + q[1] * P.ba[1] + q[2] * P.ba[2]) / P.baba;
        s = std::clamp(s, 0.0f, 1.0f);
      }
      const float w[3] = {q[0] - s * P.ba[0], q[1] - s * P.ba[1], q[2] - s * P.ba[2]};
      const float len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      const float inv = len > 0 ? 1.0f / len : 0.0f;
      n[0] = w[0] * inv, n[1] = w[1] * inv, n[2] = w[2] * inv;
      return;
    }
    case PrimitiveKind::kPlane:
      from_local(0, 0, 1);
      return;
  }
}

inline uint8_t ToByte(float c) {
  const float v = c * 255.0f + 0.5f;
  return static_cast<uint8_t>(v >= 255.0f ? 255.0f : (v <= 0.0f ? 0.0f : v));
}

}  // namespace

void Render(const Scene& scene, const CameraIntrinsics& cam, const Eigen::Isometry3d& T_cell_camera,
            RenderOutput& out) {
  const int W = cam.width, H = cam.height;
  const size_t N = size_t(W) * size_t(H);
  if (out.width != W || out.height != H || out.rgb8.size() != 3 * N) {
    out.width = W, out.height = H;
    out.rgb8.assign(3 * N, 0);
    out.depth16.assign(N, 0);
    out.label.assign(N, 0);
    out.depth_m.assign(N, 0);
    out.cos_incidence.assign(N, 0);
    out.hit.assign(N, -1);
  }
  const CameraIntrinsics& c0 = out.rays_for;
  if (out.ray_x.size() != size_t(W) || out.ray_y.size() != size_t(H) || c0.fx != cam.fx ||
      c0.fy != cam.fy || c0.cx != cam.cx || c0.cy != cam.cy) {
    out.rays_for = cam;
    out.ray_x.resize(W);
    out.ray_y.resize(H);
    out.inv_ray_norm.resize(N);
    for (int u = 0; u < W; ++u) out.ray_x[u] = static_cast<float>((u - cam.cx) / cam.fx);
    for (int v = 0; v < H; ++v) out.ray_y[v] = static_cast<float>((v - cam.cy) / cam.fy);
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        const float x = out.ray_x[u], y = out.ray_y[v];
        out.inv_ray_norm[size_t(v) * W + u] = 1.0f / std::sqrt(x * x + y * y + 1.0f);
      }
    }
  }
  std::fill(out.depth_m.begin(), out.depth_m.end(), kInf);
  std::fill(out.hit.begin(), out.hit.end(), -1);

  const Eigen::Isometry3d T_camera_cell = T_cell_camera.inverse();
  out.prims.clear();
  for (const Primitive& p : scene.primitives) out.prims.push_back(Prepare(p, T_camera_cell, cam));

  for (size_t k = 0; k < out.prims.size(); ++k) {
    const CameraPrimitive& P = out.prims[k];
    if (P.u1 < P.u0 || P.v1 < P.v0) continue;
    const auto id = static_cast<int32_t>(k);
    switch (static_cast<PrimitiveKind>(P.kind)) {
      case PrimitiveKind::kBox:
        Raster<HitBox>(P, id, out);
        break;
      case PrimitiveKind::kCylinder:
        Raster<HitCylinder>(P, id, out);
        break;
      case PrimitiveKind::kCapsule:
        Raster<HitCapsule>(P, id, out);
        break;
      case PrimitiveKind::kSphere:
        Raster<HitSphere>(P, id, out);
        break;
      case PrimitiveKind::kPlane:
        Raster<HitPlane>(P, id, out);
        break;
    }
  }

  // Shading: Lambert with the scene's light, turned into the camera frame.
  const Eigen::Vector3d Ld = (T_camera_cell.linear() * scene.light_dir_cell).normalized();
  const float L[3] = {float(Ld.x()), float(Ld.y()), float(Ld.z())};
  auto shade = [&](const CameraPrimitive& P, const float n[3], uint8_t rgb[3]) {
    const float lambert = std::max(0.0f, n[0] * L[0] + n[1] * L[1] + n[2] * L[2]);
    const float s = scene.ambient + scene.diffuse * lambert;
    rgb[0] = ToByte(P.albedo[0] * s);
    rgb[1] = ToByte(P.albedo[1] * s);
    rgb[2] = ToByte(P.albedo[2] * s);
  };
  // Flat faces have one colour each: a box's six (face 2 i + (sign > 0) has the outward
  // normal +-m row i), a plane's one (the side the camera is on).
  for (CameraPrimitive& P : out.prims) {
    if (P.kind == static_cast<int>(PrimitiveKind::kBox)) {
      for (int f = 0; f < 6; ++f) {
        const float sign = (f & 1) ? 1.0f : -1.0f;
        const float* row = &P.m[3 * (f >> 1)];
        const float n[3] = {sign * row[0], sign * row[1], sign * row[2]};
        shade(P, n, P.face_rgb[f]);
      }
    } else if (P.kind == static_cast<int>(PrimitiveKind::kPlane)) {
      const float sign = P.o[2] >= 0 ? 1.0f : -1.0f;
      const float n[3] = {sign * P.m[6], sign * P.m[7], sign * P.m[8]};
      shade(P, n, P.face_rgb[0]);
    }
  }
  const float bg_z = static_cast<float>(scene.background_depth_m);
  for (int v = 0; v < H; ++v) {
    const float y = out.ray_y[v];
    const size_t row = size_t(v) * W;
    float* __restrict zs = out.depth_m.data() + row;
    float* __restrict cs = out.cos_incidence.data() + row;  // n . (x, y, 1) first
    uint16_t* __restrict labels = out.label.data() + row;
    const int32_t* __restrict hits = out.hit.data() + row;
    for (int u = 0; u < W; ++u) {
      uint8_t* rgb = &out.rgb8[3 * (row + u)];
      const int32_t k = hits[u];
      if (k < 0) {
        rgb[0] = scene.background_rgb[0], rgb[1] = scene.background_rgb[1];
        rgb[2] = scene.background_rgb[2];
        labels[u] = 0;
        zs[u] = bg_z > 0 ? bg_z : 0;
        cs[u] = bg_z > 0 ? -1.0f : 0.0f;  // frontal
        continue;
      }
      const CameraPrimitive& P = out.prims[size_t(k)];
      const float x = out.ray_x[u], z = zs[u];
      labels[u] = P.label;
      switch (static_cast<PrimitiveKind>(P.kind)) {
        case PrimitiveKind::kBox: {
          const Dir d = Local(P, x, y);
          const float q[3] = {std::fabs(P.o[0] + z * d.x) * P.inv_h[0],
                              std::fabs(P.o[1] + z * d.y) * P.inv_h[1],
                              std::fabs(P.o[2] + z * d.z) * P.inv_h[2]};
          const int a = q[0] >= q[1] ? (q[0] >= q[2] ? 0 : 2) : (q[1] >= q[2] ? 1 : 2);
          const float da = a == 0 ? d.x : (a == 1 ? d.y : d.z);
          const float qa = P.o[a] + z * da;  // which of the two faces
          const int f = 2 * a + (qa > 0);
          rgb[0] = P.face_rgb[f][0], rgb[1] = P.face_rgb[f][1], rgb[2] = P.face_rgb[f][2];
          cs[u] = (qa > 0 ? da : -da);  // n . (x, y, 1) = +-(m row a) . (x, y, 1)
          continue;
        }
        case PrimitiveKind::kPlane: {
          rgb[0] = P.face_rgb[0][0], rgb[1] = P.face_rgb[0][1], rgb[2] = P.face_rgb[0][2];
          const float dz = P.m[6] * x + P.m[7] * y + P.m[8];
          cs[u] = P.o[2] >= 0 ? dz : -dz;
          continue;
        }
        default: {
          float n[3] = {0, 0, 1};
          Normal(P, x, y, z, n);
          float nd = n[0] * x + n[1] * y + n[2];
          if (nd > 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2], nd = -nd;  // face the camera
          cs[u] = nd;
          shade(P, n, rgb);
        }
      }
    }
    // Vectorised: |cos| of the incidence angle, and the depth in mm.
    uint16_t* __restrict d16 = out.depth16.data() + row;
    const float* __restrict inv_norm = out.inv_ray_norm.data() + row;
    for (int u = 0; u < W; ++u) {
      const float c = std::fabs(cs[u]) * inv_norm[u];
      cs[u] = std::min(c, 1.0f);
      const float z = zs[u];
      const float mm = z < 65.5f ? z * 1000.0f + 0.5f : 0.0f;
      d16[u] = static_cast<uint16_t>(static_cast<int32_t>(mm));
    }
  }
}

}  // namespace hrc::sim
