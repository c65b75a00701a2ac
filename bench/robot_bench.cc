// bench/robot_bench.cc — the cost of sim/robot's kinematics per call (sim/robot/README.md):
//   link_poses     RobotModel::LinkPoses, all 23 links of config/robots/hiro.urdf;
//   grasp_frame    RobotModel::FramePose of LARM_GRASP (the whole tree, then one pick);
//   hand_fk        the baseline: the left arm's chain written out by hand, seven fixed
//                  transforms and six rotations about the written axes, nothing else;
//   arm_ik         SolveArmIk (left) from a seed 0.3 rad off a reachable configuration;
// then grasp_frame / hand_fk. Configurations: 64, seeded (SplitMix64), the same every run.
// The bench checks that hand_fk and grasp_frame agree (exits 1 if not).
// Run: build-dir/bench/robot_bench [Google Benchmark flags]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "sim/draw/draw.h"
#include "sim/robot/ik.h"
#include "sim/robot/robot_model.h"

namespace {

using namespace hrc::sim;

struct Rng {
  uint64_t s;
  uint64_t Next() { return SplitMixNext(s); }
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(Next() >> 11) * 0x1.0p-53;
  }
};

struct Fixture {
  RobotModel model;
  std::vector<Eigen::VectorXd> q, seed;
  std::vector<Eigen::Isometry3d> target;
};

const Fixture& Get() {
  static const Fixture* f = [] {
    hrc::Result<RobotModel> r = RobotModel::Load(HRC_ROBOT_URDF);
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
      std::exit(1);
    }
    auto* fx = new Fixture{std::move(r).value(), {}, {}, {}};
    Rng rng{42};
    for (int k = 0; k < 64; ++k) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(fx->model.dof()));
      for (size_t i = kLeftArm; i < kLeftArm + kArmDof; ++i) {
        const JointLimits& l = fx->model.actuated(i).limits;
        const double m = 0.1 * (l.upper - l.lower);
        q[i] = rng.Uniform(l.lower + m, l.upper - m);
      }
      Eigen::VectorXd s = q;
      for (size_t i = kLeftArm; i < kLeftArm + kArmDof; ++i) s[i] += rng.Uniform(-0.3, 0.3);
      fx->q.push_back(q);
      fx->seed.push_back(fx->model.Clamp(s));
      fx->target.push_back(*fx->model.FramePose(q, kLeftGraspFrame));
    }
    return fx;
  }();
  return *f;
}

Eigen::Isometry3d Fixed(double x, double y, double z, double roll) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return t;
}

// The left arm from config/robots/hiro.urdf, by hand (waist at 0).
Eigen::Isometry3d HandFk(const Eigen::VectorXd& q) {
  static const Eigen::Isometry3d j0 = Fixed(0, 0.145, 0.370296, -0.261799),
                                 j2 = Fixed(0, 0.095, -0.25, 0), j3 = Fixed(-0.03, 0, 0, 0),
                                 j4 = Fixed(0, 0, -0.235, 0), j5 = Fixed(-0.047, 0, -0.09, 0),
                                 grasp = Fixed(0, 0, -0.11, 3.14159265358979);
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                        z = Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d t = j0;
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 0], z));
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 1], y));
  t = t * j2;
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 2], y));
  t = t * j3;
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 3], z));
  t = t * j4;
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 4], y));
  t = t * j5;
  t.rotate(Eigen::AngleAxisd(q[kLeftArm + 5], x));
  return t * grasp;
}

void BM_LinkPoses(benchmark::State& state) {
  const Fixture& f = Get();
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(f.model.LinkPoses(f.q[k++ & 63]));
}
void BM_GraspFrame(benchmark::State& state) {
  const Fixture& f = Get();
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(f.model.FramePose(f.q[k++ & 63], kLeftGraspFrame));
}
void BM_HandFk(benchmark::State& state) {
  const Fixture& f = Get();
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(HandFk(f.q[k++ & 63]));
}
void BM_ArmIk(benchmark::State& state) {
  const Fixture& f = Get();
  size_t k = 0, solved = 0, calls = 0;
  for (auto _ : state) {
    const IkResult r = SolveArmIk(f.model, Arm::kLeft, f.target[k & 63], f.seed[k & 63]);
    ++k;
    ++calls;
    solved += r.success ? 1 : 0;
    benchmark::DoNotOptimize(r);
  }
  state.counters["solved_share"] = static_cast<double>(solved) / static_cast<double>(calls);
}
BENCHMARK(BM_LinkPoses);
BENCHMARK(BM_GraspFrame);
BENCHMARK(BM_HandFk);
BENCHMARK(BM_ArmIk);

// ns per call over `n` calls, the best of 5 runs.
template <typename F>
double NsPerCall(F&& f, int n) {
  double best = 1e300;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) f(i);
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / n);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const Fixture& f = Get();
  for (size_t k = 0; k < 64; ++k) {
    const Eigen::Isometry3d a = HandFk(f.q[k]), b = f.target[k];
    if (!a.isApprox(b, 1e-12)) {
      std::fprintf(stderr, "hand_fk and grasp_frame disagree at configuration %zu\n", k);
      return 1;
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  double sink = 0;
  const double model_ns = NsPerCall(
      [&](int i) { sink += f.model.FramePose(f.q[i & 63], kLeftGraspFrame)->translation().x(); },
      20000);
  const double hand_ns =
      NsPerCall([&](int i) { sink += HandFk(f.q[i & 63]).translation().x(); }, 20000);
  std::printf("grasp_frame %.0f ns/call, hand_fk %.0f ns/call, ratio %.1f (checksum %.3f)\n",
              model_ns, hand_ns, model_ns / hand_ns, sink);
  return 0;
}
