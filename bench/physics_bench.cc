// bench/physics_bench.cc — sim/physics (sim/physics/README.md, "Figures"): CPU time per
// simulated second of the table cell's scene through PhysicsWorld, beside the same scene
// stepped by bare Bullet calls written here (no wrapper), in the same process.
//
// The scene, 30 bodies: the work table (static); the tabletop, four legs (two standing, two
// lying) and four brackets (dynamic); a robot arm of 14 kinematic capsules sweeping over the
// parts, and a person's 6 kinematic capsules (upper arms, forearms, hands) moving at the
// table's edge, knocking legs now and then. Both sides build the same Bullet world the same
// way (sweep-and-prune broadphase, deterministic pair order, multipoint manifolds, bodies in
// name order) and move the kinematic bodies to the same poses each step. They differ in the
// last bits: the wrapper derives kinematic velocities in double, bare Bullet in float.
//
// Rows (one Google Benchmark iteration = one simulated second; CPU time of the process):
//   wrapper_240hz / bare_240hz, wrapper_1khz / bare_1khz: ms of CPU per simulated second,
// and the ratio wrapper / bare (the wrapper's overhead) at each rate.
//
// Run: build-dir/bench/physics_bench [--seconds N] [Google Benchmark flags]
#include <benchmark/benchmark.h>
#include <btBulletDynamicsCommon.h>
#include <time.h>

#include <BulletCollision/BroadphaseCollision/btAxisSweep3.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/physics/physics_world.h"
#include "sim/physics/table_cell.h"

namespace {

namespace sim = hrc::sim;
using sim::Pose;

constexpr double kPi = 3.14159265358979323846;

double ProcessCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

Pose At(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}
Pose Turned(const Pose& p, double angle, const Eigen::Vector3d& axis) {
  Pose q = p;
  q.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return q;
}

// ---- The scene --------------------------------------------------------------------------

const sim::WorkTableGeometry kTable;
const sim::SmallTableGeometry kSmall;
const double kTop = kTable.TopZ();

sim::BodySpec Capsule(const std::string& name, double r, double half) {
  sim::BodySpec s;
  s.name = name;
  s.shape = sim::Shape::Capsule(r, half);
  s.kinematic = true;
  return s;
}

// Robot link i (0..13) at time t: a chain hanging from a base above the table's far side,
// its joints swinging; the lower links pass through the parts' area.
Pose RobotLink(int i, double t) {
  const double swing = 0.35 * std::sin(0.7 * t);
  const double reach = 0.2 + 0.15 * std::sin(0.5 * t + 1.0);
  const double s = i / 13.0;
  const double x = 0.5 + reach * s * std::cos(swing);
  const double y = 0.35 - 0.55 * s + 0.1 * std::sin(1.1 * t + s);
  const double z = kTop + 0.6 - 0.5 * s + 0.03 * std::sin(2.0 * t + 3 * s);
  return Turned(At(x, y, z), 0.4 * t + s, Eigen::Vector3d(1, 0.5, 0.2));
}
// Person capsule j (0..5: upper arm, forearm, hand; left then right) at time t.
Pose PersonPart(int j, double t) {
  const int side = j < 3 ? -1 : 1;
  const int seg = j % 3;
  const double phase = 0.9 * t + (side > 0 ? 1.7 : 0.0);
  const double x = 0.5 + side * 0.25 + 0.12 * std::sin(phase);
  const double y = -0.55 + 0.12 * seg + 0.08 * std::sin(1.3 * phase);
  const double z = kTop + 0.25 - 0.08 * seg + 0.06 * std::cos(phase);
  return Turned(At(x, y, z), kPi / 2 + 0.3 * std::sin(phase), Eigen::Vector3d::UnitX());
}

struct Scene {
  std::vector<sim::BodySpec> specs;  // sorted by name (both sides insert in that order)
  std::vector<size_t> robot, person; // indices into specs
};

Scene MakeScene() {
  Scene s;
  s.specs.push_back(sim::WorkTableSpec(kTable));
  s.specs.push_back(sim::TabletopSpec(kSmall, At(0.4, 0.0, kTop + 0.016)));
  const double h = kSmall.leg_length / 2;
  s.specs.push_back(sim::LegSpec(kSmall, At(0.85, 0.25, kTop + h), "leg1"));
  s.specs.push_back(sim::LegSpec(kSmall, At(0.85, -0.3, kTop + h), "leg2"));
  s.specs.push_back(sim::LegSpec(
      kSmall, Turned(At(0.95, 0.0, kTop + 0.021), kPi / 2, Eigen::Vector3d::UnitX()), "leg3"));
  s.specs.push_back(sim::LegSpec(
      kSmall, Turned(At(1.03, 0.0, kTop + 0.021), kPi / 2, Eigen::Vector3d::UnitX()), "leg4"));
  for (int i = 0; i < 4; ++i) {
    sim::BodySpec b;
    b.name = "bracket" + std::to_string(i);
    b.shape = sim::Shape::Box({0.02, 0.02, 0.01});
    b.mass_kg = 0.05;
    b.pose = At(0.2 + 0.08 * i, 0.3, kTop + 0.011);
    s.specs.push_back(b);
  }
  for (int i = 0; i < 14; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "robot_link%02d", i);
    s.specs.push_back(Capsule(name, 0.035, 0.05));
    s.specs.back().pose = RobotLink(i, 0);
  }
  static const char* kPerson[] = {"person_l_upper", "person_l_fore", "person_l_hand",
                                  "person_r_upper", "person_r_fore", "person_r_hand"};
  for (int j = 0; j < 6; ++j) {
    s.specs.push_back(Capsule(kPerson[j], j % 3 == 2 ? 0.04 : 0.035, j % 3 == 2 ? 0.04 : 0.12));
    s.specs.back().pose = PersonPart(j, 0);
  }
  std::sort(s.specs.begin(), s.specs.end(),
            [](const sim::BodySpec& a, const sim::BodySpec& b) { return a.name < b.name; });
  for (size_t k = 0; k < s.specs.size(); ++k) {
    if (s.specs[k].name.rfind("robot_link", 0) == 0) s.robot.push_back(k);
    if (s.specs[k].name.rfind("person_", 0) == 0) s.person.push_back(k);
  }
  return s;
}

// The kinematic body at index k of the scene, at time t.
Pose KinematicPose(const Scene& s, size_t k, double t) {
  for (size_t i = 0; i < s.robot.size(); ++i) {
    if (s.robot[i] == k) return RobotLink(static_cast<int>(i), t);
  }
  for (size_t j = 0; j < s.person.size(); ++j) {
    if (s.person[j] == k) return PersonPart(static_cast<int>(j), t);
  }
  std::abort();
}

// ---- Through the wrapper -----------------------------------------------------------------

struct WrapperRun {
  explicit WrapperRun(int hz) : hz(hz), w(sim::PhysicsConfig{.rate_hz = hz}) {
    for (const sim::BodySpec& b : scene.specs) ids.push_back(*w.AddBody(b));
    for (size_t k = 0; k < scene.specs.size(); ++k) {
      if (scene.specs[k].kinematic) kin.push_back(k);
    }
  }
  void Step() {
    const double t = static_cast<double>(w.StepCount() + 1) / hz;
    for (size_t k : kin) (void)w.SetKinematicPose(ids[k], KinematicPose(scene, k, t));
    w.Step();
  }
  int hz;
  Scene scene = MakeScene();
  sim::PhysicsWorld w;
  std::vector<sim::BodyId> ids;
  std::vector<size_t> kin;
};

// ---- Bare Bullet --------------------------------------------------------------------------

btTransform Bt(const Pose& p) {
  const Eigen::Matrix3d& r = p.linear();
  const Eigen::Vector3d o = p.translation();
  return btTransform(btMatrix3x3(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)),
                                 btScalar(r(1, 0)), btScalar(r(1, 1)), btScalar(r(1, 2)),
                                 btScalar(r(2, 0)), btScalar(r(2, 1)), btScalar(r(2, 2))),
                     btVector3(btScalar(o.x()), btScalar(o.y()), btScalar(o.z())));
}

class SkipStaticPairs : public btCollisionDispatcher {
 public:
  using btCollisionDispatcher::btCollisionDispatcher;
  bool needsCollision(const btCollisionObject* a, const btCollisionObject* b) override {
    if (a->isStaticOrKinematicObject() && b->isStaticOrKinematicObject()) return false;
    return btCollisionDispatcher::needsCollision(a, b);
  }
};

struct BareRun {
  explicit BareRun(int hz) : hz(hz), dt(btScalar(1.0 / hz)) {
    config.setConvexConvexMultipointIterations(3, 3);
    config.setPlaneConvexMultipointIterations(3, 3);
    const btScalar e = 8;
    broadphase = std::make_unique<btAxisSweep3>(btVector3(-e, -e, -e), btVector3(e, e, e),
                                                static_cast<unsigned short>(scene.specs.size() + 8),
                                                nullptr, true);
    world = std::make_unique<btDiscreteDynamicsWorld>(&dispatcher, broadphase.get(), &solver,
                                                      &config);
    world->setGravity(btVector3(0, 0, btScalar(-9.81)));
    world->setForceUpdateAllAabbs(false);
    world->getDispatchInfo().m_deterministicOverlappingPairs = true;
    for (const sim::BodySpec& s : scene.specs) {
      std::unique_ptr<btCollisionShape> shape;
      const sim::Shape& sh = s.shape;
      if (sh.kind == sim::Shape::Kind::kBox) {
        shape = std::make_unique<btBoxShape>(btVector3(btScalar(sh.half_extents.x()),
                                                       btScalar(sh.half_extents.y()),
                                                       btScalar(sh.half_extents.z())));
        shape->setMargin(btScalar(std::min(0.002, 0.25 * sh.half_extents.minCoeff())));
      } else if (sh.kind == sim::Shape::Kind::kCylinder) {
        shape = std::make_unique<btCylinderShapeZ>(
            btVector3(btScalar(sh.radius), btScalar(sh.radius), btScalar(sh.half_length)));
        shape->setMargin(btScalar(std::min(0.002, 0.25 * std::min(sh.radius, sh.half_length))));
      } else {
        shape = std::make_unique<btCapsuleShapeZ>(btScalar(sh.radius), btScalar(2 * sh.half_length));
      }
      const bool dynamic = !s.kinematic && s.mass_kg > 0;
      btScalar mass = dynamic ? btScalar(s.mass_kg) : 0;
      btVector3 inertia(0, 0, 0);
      if (dynamic) shape->calculateLocalInertia(mass, inertia);
      btRigidBody::btRigidBodyConstructionInfo ci(mass, nullptr, shape.get(), inertia);
      ci.m_startWorldTransform = Bt(s.pose);
      ci.m_friction = btScalar(s.friction);
      ci.m_rollingFriction = btScalar(s.rolling_friction);
      ci.m_restitution = btScalar(s.restitution);
      ci.m_linearDamping = btScalar(s.linear_damping);
      ci.m_angularDamping = btScalar(s.angular_damping);
      ci.m_linearSleepingThreshold = btScalar(0.01);
      ci.m_angularSleepingThreshold = btScalar(0.05);
      auto rb = std::make_unique<btRigidBody>(ci);
      if (s.kinematic) {
        rb->setCollisionFlags((rb->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                              btCollisionObject::CF_KINEMATIC_OBJECT);
      }
      world->addRigidBody(rb.get(), btBroadphaseProxy::DefaultFilter,
                          btBroadphaseProxy::AllFilter);
      if (s.kinematic) rb->forceActivationState(DISABLE_DEACTIVATION);
      shapes.push_back(std::move(shape));
      bodies.push_back(std::move(rb));
    }
    for (size_t k = 0; k < scene.specs.size(); ++k) {
      if (scene.specs[k].kinematic) kin.push_back(k);
    }
  }
  ~BareRun() {
    for (auto& b : bodies) world->removeRigidBody(b.get());
  }
  BareRun(const BareRun&) = delete;
  BareRun& operator=(const BareRun&) = delete;
  void Step() {
    ++steps;
    const double t = static_cast<double>(steps) / hz;
    for (size_t k : kin) bodies[k]->setWorldTransform(Bt(KinematicPose(scene, k, t)));
    world->stepSimulation(dt, 0, dt);
  }
  int hz;
  btScalar dt;
  int64_t steps = 0;
  Scene scene = MakeScene();
  btDefaultCollisionConfiguration config;
  SkipStaticPairs dispatcher{&config};
  btSequentialImpulseConstraintSolver solver;
  std::unique_ptr<btAxisSweep3> broadphase;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<size_t> kin;
};

// ---- Benchmarks ---------------------------------------------------------------------------

int g_seconds = 10;
std::map<std::string, double> g_ms;  // row -> CPU ms per simulated second

template <class Run>
void BM_Scene(benchmark::State& state, const char* row, int hz) {
  Run run(hz);
  for (int i = 0; i < hz / 2; ++i) run.Step();  // warm up: the parts settle
  double total = 0;
  for (auto _ : state) {
    const double c0 = ProcessCpuMs();
    for (int i = 0; i < hz; ++i) run.Step();
    const double ms = ProcessCpuMs() - c0;
    total += ms;
    state.SetIterationTime(ms / 1e3);
  }
  g_ms[row] = total / static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_sim_s"] = g_ms[row];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      g_seconds = std::max(1, std::atoi(argv[++i]));
      continue;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  struct Row {
    const char* name;
    int hz;
    bool wrapper;
  };
  static const Row kRows[] = {{"wrapper_240hz", 240, true},
                              {"bare_240hz", 240, false},
                              {"wrapper_1khz", 1000, true},
                              {"bare_1khz", 1000, false}};
  for (const Row& r : kRows) {
    auto* b = r.wrapper ? benchmark::RegisterBenchmark(
                              r.name, [r](benchmark::State& s) { BM_Scene<WrapperRun>(s, r.name, r.hz); })
                        : benchmark::RegisterBenchmark(
                              r.name, [r](benchmark::State& s) { BM_Scene<BareRun>(s, r.name, r.hz); });
    b->Iterations(g_seconds)->UseManualTime()->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();

  const Scene scene = MakeScene();
  std::printf("\nphysics_bench: the table cell, %zu bodies (%zu kinematic moving), %d simulated s "
              "per row after 0.5 s of warm-up; CPU ms per simulated second\n",
              scene.specs.size(), scene.robot.size() + scene.person.size(), g_seconds);
  std::printf("%-8s %14s %14s %8s\n", "rate", "wrapper_ms", "bare_ms", "ratio");
  for (int hz : {240, 1000}) {
    const std::string w = hz == 240 ? "wrapper_240hz" : "wrapper_1khz";
    const std::string b = hz == 240 ? "bare_240hz" : "bare_1khz";
    if (!g_ms.count(w) || !g_ms.count(b)) continue;  // filtered out
    std::printf("%-8d %14.2f %14.2f %8.3f\n", hz, g_ms[w], g_ms[b], g_ms[w] / g_ms[b]);
  }
  std::printf("(ms per simulated second / 10 = %% of one core at real time)\n");
  return 0;
}
