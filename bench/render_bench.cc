// bench/render_bench.cc — sim/render (sim/render/README.md): ms per frame of Render and of
// Render + ApplyKinectNoise for a table cell seen from a head camera 1 m above the table
// (29 primitives: floor, work table, tabletop with four leg sockets, four legs, a robot
// arm of a base, five capsule links and two gripper fingers, a person's torso, head, arms
// and gloved hands, a screwdriver and a parts bin), at
// 640x480 and 320x240, beside the baseline in the same process: a bare brute-force loop
// that casts every pixel's ray against every primitive (float, camera frame, the same
// intersection formulas and the same shading), with no screen rectangles.
//
// Rows (p50 and mean of the thread's CPU time per frame, and p50 of wall time, over a fixed
// number of frames; the ratio and the goals use the CPU time):
//   render_{vga,qvga}         Render
//   render_noise_{vga,qvga}   Render + ApplyKinectNoise (a new seed per frame)
//   noise_{vga,qvga}          ApplyKinectNoise alone
//   brute_force_{vga,qvga}    the baseline
// then the ratio brute_force / render, and whether the baseline's depth image equals
// Render's (pixels within 1 mm). Goals: render + noise <= 5 ms, noise <= ~1.3 ms at 640x480.
//
// Run: build-dir/bench/render_bench [--frames N] [Google Benchmark flags]
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "sim/render/example_scene.h"
#include "sim/render/kinect_noise.h"
#include "sim/render/render.h"

namespace {

using Clock = std::chrono::steady_clock;
using Eigen::Isometry3d;
using Eigen::Vector3d;
using namespace hrc::sim;

// ---- The baseline: every pixel's ray against every primitive ----

constexpr float kInf = std::numeric_limits<float>::infinity();

struct BrutePrim {
  PrimitiveKind kind;
  float m[9], o[3], h[3], r, c[3], w[3], op[3], ow, len, e[3];  // e: b - a
  float albedo[3];
  uint16_t label;
};

struct Brute {
  std::vector<BrutePrim> prims;
  std::vector<uint8_t> rgb;
  std::vector<uint16_t> depth, label;
};

float SphereT(float x, float y, float dd, float ox, float oy, float oz, float r) {
  const float b = ox * x + oy * y + oz;
  const float cx = oy - oz * y, cy = oz * x - ox, cz = ox * y - oy * x;
  const float h = dd * r * r - (cx * cx + cy * cy + cz * cz);
  if (h < 0) return kInf;
  const float t = (-b - std::sqrt(h)) / dd;
  return t > kRenderNearM ? t : kInf;
}

float BruteHit(const BrutePrim& P, float x, float y, float n[3]) {
  const float dx = P.m[0] * x + P.m[1] * y + P.m[2], dy = P.m[3] * x + P.m[4] * y + P.m[5],
              dz = P.m[6] * x + P.m[7] * y + P.m[8];
  const float dd = x * x + y * y + 1;
  auto from_local = [&](float a, float b, float c) {
    n[0] = P.m[0] * a + P.m[3] * b + P.m[6] * c;
    n[1] = P.m[1] * a + P.m[4] * b + P.m[7] * c;
    n[2] = P.m[2] * a + P.m[5] * b + P.m[8] * c;
  };
  switch (P.kind) {
    case PrimitiveKind::kBox: {
      const float d[3] = {dx, dy, dz};
      float tmin = -kInf, tmax = kInf;
      int axis = 0;
      float sign = 1;
      for (int i = 0; i < 3; ++i) {
        const float a = (-P.h[i] - P.o[i]) / d[i], b = (P.h[i] - P.o[i]) / d[i];
        const float lo = std::min(a, b), hi = std::max(a, b);
        if (lo > tmin) tmin = lo, axis = i, sign = a < b ? -1.0f : 1.0f;
        tmax = std::min(tmax, hi);
      }
      if (!(tmin <= tmax && tmin > kRenderNearM)) return kInf;
      from_local(axis == 0 ? sign : 0, axis == 1 ? sign : 0, axis == 2 ? sign : 0);
      return tmin;
    }
    case PrimitiveKind::kCylinder: {
      float best = kInf;
      const float a = dx * dx + dy * dy, b = P.o[0] * dx + P.o[1] * dy;
      const float cr = P.o[0] * dy - P.o[1] * dx, disc = a * P.r * P.r - cr * cr;
      if (disc >= 0) {
        const float t = (-b - std::sqrt(disc)) / a, z = P.o[2] + t * dz;
        if (t > kRenderNearM && std::fabs(z) <= P.h[2]) {
          best = t;
          from_local((P.o[0] + t * dx) / P.r, (P.o[1] + t * dy) / P.r, 0);
        }
      }
      const float t = std::min((P.h[2] - P.o[2]) / dz, (-P.h[2] - P.o[2]) / dz);
      const float qx = P.o[0] + t * dx, qy = P.o[1] + t * dy;
      if (t > kRenderNearM && t < best && qx * qx + qy * qy <= P.r * P.r) {
        best = t;
        from_local(0, 0, P.o[2] + t * dz > 0 ? 1.0f : -1.0f);
      }
      return best;
    }
    case PrimitiveKind::kCapsule:
    case PrimitiveKind::kSphere: {
      float t = kInf, s = 0;
      if (P.kind == PrimitiveKind::kCapsule) {
        const float dw = P.w[0] * x + P.w[1] * y + P.w[2];
        const float px = x - dw * P.w[0], py = y - dw * P.w[1], pz = 1 - dw * P.w[2];
        const float a = px * px + py * py + pz * pz;
        const float b = P.op[0] * px + P.op[1] * py + P.op[2] * pz;
        const float cx = P.op[1] * pz - P.op[2] * py, cy = P.op[2] * px - P.op[0] * pz,
                    cz = P.op[0] * py - P.op[1] * px;
        const float disc = a * P.r * P.r - (cx * cx + cy * cy + cz * cz);
        if (disc < 0) return kInf;
        t = (-b - std::sqrt(disc)) / a;
        s = P.ow + t * dw;
        if (!(s > 0 && s < P.len && t > kRenderNearM)) {
          const bool at_b = s > 0;
          t = SphereT(x, y, dd, at_b ? -P.c[0] - P.e[0] : -P.c[0],
                      at_b ? -P.c[1] - P.e[1] : -P.c[1], at_b ? -P.c[2] - P.e[2] : -P.c[2], P.r);
        }
      } else {
        t = SphereT(x, y, dd, -P.c[0], -P.c[1], -P.c[2], P.r);
      }
      if (t == kInf) return kInf;
      const float qx = t * x - P.c[0], qy = t * y - P.c[1], qz = t - P.c[2];
      float k = 0;
      if (P.kind == PrimitiveKind::kCapsule) {
        k = std::clamp((qx * P.e[0] + qy * P.e[1] + qz * P.e[2]) / (P.len * P.len), 0.0f, 1.0f);
      }
      const float wx = qx - k * P.e[0], wy = qy - k * P.e[1], wz = qz - k * P.e[2];
      const float inv = 1.0f / std::sqrt(wx * wx + wy * wy + wz * wz);
      n[0] = wx * inv, n[1] = wy * inv, n[2] = wz * inv;
      return t;
    }
    case PrimitiveKind::kPlane: {
      const float t = -P.o[2] / dz;
      if (!(t > kRenderNearM)) return kInf;
      from_local(0, 0, 1);
      return t;
    }
  }
  return kInf;
}

void BruteRender(const Scene& s, const CameraIntrinsics& cam, const Isometry3d& T_cell_camera,
                 Brute& out) {
  const int W = cam.width, H = cam.height;
  out.rgb.resize(size_t(W) * H * 3);
  out.depth.resize(size_t(W) * H);
  out.label.resize(size_t(W) * H);
  const Isometry3d T_camera_cell = T_cell_camera.inverse();
  out.prims.clear();
  for (const Primitive& p : s.primitives) {
    BrutePrim P{};
    P.kind = p.kind;
    P.label = p.label;
    for (int i = 0; i < 3; ++i) P.albedo[i] = p.albedo[i];
    const Isometry3d T = T_camera_cell * p.pose;
    const Eigen::Matrix3d M = T.linear().transpose();
    const Vector3d o = -(M * T.translation());
    for (int i = 0; i < 9; ++i) P.m[i] = float(M(i / 3, i % 3));
    for (int i = 0; i < 3; ++i) P.o[i] = float(o[i]);
    P.r = float(p.radius);
    P.h[0] = float(p.kind == PrimitiveKind::kBox ? p.half_extents[0] : p.radius);
    P.h[1] = float(p.kind == PrimitiveKind::kBox ? p.half_extents[1] : p.radius);
    P.h[2] = float(p.kind == PrimitiveKind::kBox ? p.half_extents[2] : p.half_length);
    const Vector3d a =
        T_camera_cell * (p.kind == PrimitiveKind::kCapsule ? p.a : p.pose.translation());
    const Vector3d b = T_camera_cell * p.b;
    const Vector3d w = (b - a).normalized(), op = -a - (-a).dot(w) * w;
    for (int i = 0; i < 3; ++i) {
      P.c[i] = float(a[i]);
      P.e[i] = float(b[i] - a[i]);
      P.w[i] = float(w[i]);
      P.op[i] = float(op[i]);
    }
    P.ow = float((-a).dot(w));
    P.len = float((b - a).norm());
    out.prims.push_back(P);
  }
  const Vector3d Ld = (T_camera_cell.linear() * s.light_dir_cell).normalized();
  for (int v = 0; v < H; ++v) {
    const float y = float((v - cam.cy) / cam.fy);
    for (int u = 0; u < W; ++u) {
      const float x = float((u - cam.cx) / cam.fx);
      float best = kInf, n[3] = {0, 0, 1}, bn[3] = {0, 0, 1};
      const BrutePrim* win = nullptr;
      for (const BrutePrim& P : out.prims) {
        const float t = BruteHit(P, x, y, n);
        if (t < best) best = t, win = &P, bn[0] = n[0], bn[1] = n[1], bn[2] = n[2];
      }
      const size_t i = size_t(v) * W + u;
      if (!win) {
        out.rgb[3 * i] = out.rgb[3 * i + 1] = out.rgb[3 * i + 2] = 0;
        out.depth[i] = 0;
        out.label[i] = 0;
        continue;
      }
      if (bn[0] * x + bn[1] * y + bn[2] > 0) bn[0] = -bn[0], bn[1] = -bn[1], bn[2] = -bn[2];
      const float shade =
          s.ambient +
          s.diffuse * std::max(0.0f, float(bn[0] * Ld.x() + bn[1] * Ld.y() + bn[2] * Ld.z()));
      for (int c = 0; c < 3; ++c) {
        out.rgb[3 * i + c] = uint8_t(std::min(255.0f, win->albedo[c] * shade * 255.0f + 0.5f));
      }
      out.depth[i] = uint16_t(best * 1000.0f + 0.5f);
      out.label[i] = win->label;
    }
  }
}

// ---- Rows ----

Scene g_scene;
Isometry3d g_pose;
int g_frames = 300;
std::map<std::string, std::vector<double>> g_ms, g_wall_ms;  // per frame: CPU, wall

CameraIntrinsics Cam(int64_t qvga) {
  return qvga ? CameraIntrinsics::KinectQvga() : CameraIntrinsics::KinectVga();
}

// This thread's CPU time: the machine the figures come from is shared, and a frame's wall
// time there includes time the thread was not running.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

template <typename F>
void Timed(benchmark::State& state, const std::string& row, F&& frame) {
  std::vector<double>& v = g_ms[row];
  std::vector<double>& w = g_wall_ms[row];
  v.clear();
  w.clear();
  for (auto _ : state) {
    const double c0 = ThreadCpuMs();
    const auto a = Clock::now();
    frame();
    const auto b = Clock::now();
    const double cpu = ThreadCpuMs() - c0;
    v.push_back(cpu);
    w.push_back(std::chrono::duration<double, std::milli>(b - a).count());
    state.SetIterationTime(cpu / 1e3);
  }
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  state.counters["p50_cpu_ms"] = s[s.size() / 2];
}

const char* Res(int64_t q) { return q ? "qvga" : "vga"; }

void BM_Render(benchmark::State& state) {
  const CameraIntrinsics c = Cam(state.range(0));
  RenderOutput o;
  Render(g_scene, c, g_pose, o);  // sized once
  Timed(state, std::string("render_") + Res(state.range(0)), [&] {
    Render(g_scene, c, g_pose, o);
    benchmark::DoNotOptimize(o.rgb8.data());
  });
}

void BM_RenderNoise(benchmark::State& state) {
  const CameraIntrinsics c = Cam(state.range(0));
  RenderOutput o;
  Render(g_scene, c, g_pose, o);
  uint64_t frame = 0;
  Timed(state, std::string("render_noise_") + Res(state.range(0)), [&] {
    Render(g_scene, c, g_pose, o);
    ApplyKinectNoise(o, c, FrameSeed(1, frame++));
    benchmark::DoNotOptimize(o.depth16.data());
  });
}

void BM_Noise(benchmark::State& state) {
  const CameraIntrinsics c = Cam(state.range(0));
  RenderOutput o;
  Render(g_scene, c, g_pose, o);
  uint64_t frame = 0;
  Timed(state, std::string("noise_") + Res(state.range(0)), [&] {
    ApplyKinectNoise(o, c, FrameSeed(1, frame++));
    benchmark::DoNotOptimize(o.depth16.data());
  });
}

void BM_Brute(benchmark::State& state) {
  const CameraIntrinsics c = Cam(state.range(0));
  Brute b;
  BruteRender(g_scene, c, g_pose, b);
  Timed(state, std::string("brute_force_") + Res(state.range(0)), [&] {
    BruteRender(g_scene, c, g_pose, b);
    benchmark::DoNotOptimize(b.rgb.data());
  });
}

double P50(const std::string& row, std::map<std::string, std::vector<double>>& m = g_ms) {
  std::vector<double> s = m[row];
  if (s.empty()) return 0;
  std::sort(s.begin(), s.end());
  return s[s.size() / 2];
}

double Mean(const std::string& row) {
  const std::vector<double>& s = g_ms[row];
  double m = 0;
  for (double x : s) m += x;
  return s.empty() ? 0 : m / double(s.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      g_frames = std::max(10, std::atoi(argv[++i]));
      continue;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  g_scene = ExampleTableCell();
  g_pose = LookAt(Vector3d(0, -0.55, 1.75), Vector3d(0, 0.05, 0.72), Vector3d(0, 0, 1));

  for (int64_t q : {0, 1}) {
    const std::string r = Res(q);
    using Fn = void (*)(benchmark::State&);
    const std::pair<const char*, Fn> rows[] = {{"render_", BM_Render},
                                               {"render_noise_", BM_RenderNoise},
                                               {"noise_", BM_Noise},
                                               {"brute_force_", BM_Brute}};
    for (const auto& [name, fn] : rows) {
      benchmark::RegisterBenchmark((std::string(name) + r).c_str(), fn)
          ->Arg(q)
          ->Iterations(g_frames)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();

  // Does the baseline see what Render sees? (Depth within 1 mm, labels equal.)
  std::printf(
      "\nrender_bench: %zu primitives, head camera 1.03 m above the table, %d frames "
      "per row\n",
      g_scene.primitives.size(), g_frames);
  std::printf("%-22s %12s %12s %12s\n", "row", "p50_cpu_ms", "mean_cpu_ms", "p50_wall_ms");
  for (const char* r : {"vga", "qvga"}) {
    for (const char* row : {"render_", "render_noise_", "noise_", "brute_force_"}) {
      const std::string k = std::string(row) + r;
      if (g_ms[k].empty()) continue;
      std::printf("%-22s %12.3f %12.3f %12.3f\n", k.c_str(), P50(k), Mean(k), P50(k, g_wall_ms));
    }
  }
  int bad = 0;
  for (int64_t q : {0, 1}) {
    const CameraIntrinsics c = Cam(q);
    RenderOutput o;
    Render(g_scene, c, g_pose, o);
    Brute b;
    BruteRender(g_scene, c, g_pose, b);
    int depth_off = 0, label_off = 0;
    for (size_t i = 0; i < b.depth.size(); ++i) {
      depth_off += std::abs(int(o.depth16[i]) - int(b.depth[i])) > 1;
      label_off += o.label[i] != b.label[i];
    }
    bad += depth_off;
    const std::string r = Res(q);
    if (P50("render_" + r) > 0 && P50("brute_force_" + r) > 0) {
      std::printf(
          "ratio brute_force/render %s: p50 cpu %.2f (render %.3f ms, render+noise %.3f ms, "
          "noise %.3f ms)\n",
          r.c_str(), P50("brute_force_" + r) / P50("render_" + r), P50("render_" + r),
          P50("render_noise_" + r), P50("noise_" + r));
    }
    std::printf("baseline vs Render %s: %d pixels differ by > 1 mm, %d labels differ (ties)\n",
                r.c_str(), depth_off, label_off);
  }
  if (!g_ms["render_noise_vga"].empty()) {
    std::printf("goals at 640x480: render+noise <= 5 ms: %s; noise <= 1.3 ms: %s\n",
                P50("render_noise_vga") <= 5 ? "met" : "NOT met",
                P50("noise_vga") <= 1.3 ? "met" : "NOT met");
  }
  return bad == 0 ? 0 : 1;
}
