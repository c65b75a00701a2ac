// sim/physics/physics_test.cc — PhysicsWorld (physics_world.h): resting heights from the
// geometry, a knocked leg, holds, determinism in one process and in a fresh one, snapshot
// and restore, and AdvanceTo's remainder. Expected values are computed here from the
// geometry and from kinematics, not read back from the world.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>

#include <unistd.h>

#include "hrc/status.hpp"
#include "sim/physics/physics_world.h"
#include "sim/physics/table_cell.h"

namespace hrc::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
const WorkTableGeometry kTable;      // top at z = 0.72, centre (0.5, 0)
const SmallTableGeometry kSmall;     // legs r = 0.02, length 0.4
const double kTop = kTable.TopZ();
const double kLegH = kSmall.leg_length / 2;

Pose At(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}
Pose Rotated(const Pose& p, double angle, const Eigen::Vector3d& axis) {
  Pose q = p;
  q.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return q;
}
// The angle between a body's local z axis and the cell's z axis.
double TiltDeg(const Pose& p) {
  return std::acos(std::clamp(p.linear()(2, 2), -1.0, 1.0)) * 180 / kPi;
}

BodyId Add(PhysicsWorld& w, const BodySpec& s) {
  Result<BodyId> id = w.AddBody(s);
  EXPECT_TRUE(id.ok()) << id.status().ToString();
  return *id;
}

BodySpec Capsule(const std::string& name, double r, double half, const Pose& pose) {
  BodySpec s;
  s.name = name;
  s.shape = Shape::Capsule(r, half);
  s.kinematic = true;
  s.pose = pose;
  return s;
}

TEST(PhysicsWorld, LegDroppedUprightFallsAsGravitySaysAndRestsAtItsHalfLength) {
  PhysicsWorld w{PhysicsConfig{}};
  const BodyId table = Add(w, WorkTableSpec(kTable));
  const double z0 = kTop + kLegH + 0.1;
  const BodyId leg = Add(w, LegSpec(kSmall, At(0.5, 0, z0), "leg1"));
  EXPECT_FALSE(w.IsResting(leg) && w.StepCount() > 0);
  w.Step(10);
  // Semi-implicit Euler from rest: z_n = z0 - g dt^2 n (n + 1) / 2.
  const double dt = 1.0 / 240;
  EXPECT_NEAR(w.PoseOf(leg).translation().z(), z0 - 9.81 * dt * dt * 55, 1e-4);
  EXPECT_FALSE(w.IsResting(leg));
  EXPECT_NEAR(w.VelocityOf(leg).linear.z(), -9.81 * dt * 10, 1e-3);
  w.Step(480);  // 2 s
  const Pose p = w.PoseOf(leg);
  EXPECT_NEAR(p.translation().z(), kTop + kLegH, 0.002);
  EXPECT_NEAR(p.translation().x(), 0.5, 0.002);
  EXPECT_LT(TiltDeg(p), 1.0);
  EXPECT_TRUE(w.IsResting(leg));
  EXPECT_TRUE(w.IsResting(table));
  const std::vector<Contact> c = w.Contacts(leg);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].other, table);
  EXPECT_GT(c[0].normal.z(), 0.99);  // from the table up towards the leg
  EXPECT_NEAR(c[0].point.z(), kTop, 0.002);
  EXPECT_TRUE(w.Touching(table, leg));
}

TEST(PhysicsWorld, LegDroppedOnItsSideRestsAtItsRadius) {
  PhysicsWorld w{PhysicsConfig{}};
  Add(w, WorkTableSpec(kTable));
  const BodyId leg =
      Add(w, LegSpec(kSmall, Rotated(At(0.4, 0.1, kTop + kSmall.leg_radius + 0.1), kPi / 2,
                                     Eigen::Vector3d::UnitY()),
                     "leg1"));
  EXPECT_FALSE(w.IsResting(leg));
  w.Step(720);
  const Pose p = w.PoseOf(leg);
  EXPECT_NEAR(p.translation().z(), kTop + kSmall.leg_radius, 0.002);
  EXPECT_NEAR(TiltDeg(p), 90, 1.0);
  EXPECT_TRUE(w.IsResting(leg));
}

// A capsule (a forearm) sweeps along x at height `z` through where a standing leg is.
double TiltAfterSweep(double z, bool* touched) {
  PhysicsWorld w{PhysicsConfig{}};
  Add(w, WorkTableSpec(kTable));
  const BodyId leg = Add(w, LegSpec(kSmall, At(0.5, 0, kTop + kLegH), "leg1"));
  const auto arm_at = [&](double x) {
    return Rotated(At(x, 0, z), kPi / 2, Eigen::Vector3d::UnitX());  // its axis along y
  };
  const BodyId arm = Add(w, Capsule("forearm_r", 0.03, 0.08, arm_at(0.2)));
  w.Step(120);  // the leg settles
  EXPECT_LT(TiltDeg(w.PoseOf(leg)), 0.5);
  *touched = false;
  for (int k = 1; k <= 240; ++k) {  // 0.8 m/s for 1 s: x from 0.2 to 1.0
    EXPECT_TRUE(w.SetKinematicPose(arm, arm_at(0.2 + 0.8 * k / 240.0)).ok());
    w.Step();
    if (w.Touching(leg, arm)) *touched = true;
  }
  EXPECT_NEAR(w.VelocityOf(arm).linear.x(), 0.8, 1e-3);  // derived from the poses
  w.Step(360);
  return TiltDeg(w.PoseOf(leg));
}

TEST(PhysicsWorld, LegStandingOnTheTableKnockedByAMovingCapsuleFallsOver) {
  bool touched = false;
  EXPECT_GT(TiltAfterSweep(kTop + 0.3, &touched), 60.0);
  EXPECT_TRUE(touched);
  // The same sweep above the leg's top leaves it standing.
  EXPECT_LT(TiltAfterSweep(kTop + 0.5, &touched), 1.0);
  EXPECT_FALSE(touched);
}

// The hand's pose at step k of a path: a circle of 0.15 m in a horizontal plane while it
// turns about z and tilts about x.
Pose HandPath(int k) {
  const double t = k / 240.0;
  Pose p = At(0.5 + 0.15 * std::cos(2 * t), 0.15 * std::sin(2 * t), kTop + 0.3 + 0.05 * t);
  p.linear() = (Eigen::AngleAxisd(1.5 * t, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return p;
}

TEST(PhysicsWorld, HeldPartFollowsAKinematicHolderAndFallsOntoTheTableWhenDetached) {
  PhysicsWorld w{PhysicsConfig{}};
  Add(w, WorkTableSpec(kTable));
  const BodyId hand = Add(w, Capsule("hand_r", 0.04, 0.05, HandPath(0)));
  // Held across the palm: the leg's axis along the hand's x, 6 cm below its centre.
  const Pose rel = Rotated(At(0, 0, -0.06), kPi / 2, Eigen::Vector3d::UnitY());
  const BodyId leg = Add(w, LegSpec(kSmall, HandPath(0) * rel, "leg1"));
  ASSERT_TRUE(w.Attach(leg, hand, rel).ok());
  EXPECT_EQ(w.HolderOf(leg), hand);
  double worst = 0, worst_rot = 0;
  for (int k = 1; k <= 480; ++k) {
    ASSERT_TRUE(w.SetKinematicPose(hand, HandPath(k)).ok());
    w.Step();
    const Pose want = HandPath(k) * rel;
    const Pose got = w.PoseOf(leg);
    worst = std::max(worst, (got.translation() - want.translation()).norm());
    worst_rot = std::max(worst_rot, Eigen::AngleAxisd(got.linear().transpose() * want.linear()).angle());
    const Pose in_hand = w.PoseOf(hand).inverse() * got;
    ASSERT_LT((in_hand.translation() - rel.translation()).norm(), 1e-4) << "step " << k;
  }
  EXPECT_LT(worst, 0.001);
  EXPECT_LT(worst_rot, 1e-3);
  EXPECT_FALSE(w.IsResting(hand));
  // Stop over the table, wait a step so the hand's velocity is zero, let go.
  Pose over = At(0.6, 0, kTop + 0.15);
  ASSERT_TRUE(w.SetKinematicPose(hand, over).ok());
  w.Step(2);
  EXPECT_TRUE(w.IsResting(hand));
  ASSERT_TRUE(w.Detach(leg).ok());
  EXPECT_FALSE(w.HolderOf(leg).has_value());
  const double z_release = w.PoseOf(leg).translation().z();
  EXPECT_NEAR(z_release, kTop + 0.15 - 0.06, 1e-4);
  w.Step(720);
  const Pose p = w.PoseOf(leg);
  EXPECT_NEAR(p.translation().z(), kTop + kSmall.leg_radius, 0.002);
  EXPECT_NEAR(TiltDeg(p), 90, 1.0);
  EXPECT_TRUE(w.IsResting(leg));
}

TEST(PhysicsWorld, DetachedPartTakesItsHoldersVelocityAtItsPlace) {
  PhysicsWorld w{PhysicsConfig{}};
  const BodyId hand = Add(w, Capsule("hand_r", 0.04, 0.05, At(0, 0, 2)));
  const BodyId leg = Add(w, LegSpec(kSmall, At(0.1, 0, 2), "leg1"));
  ASSERT_TRUE(w.AttachAsIs(leg, hand).ok());
  // The hand turns about z at 1 rad/s and moves along y at 0.2 m/s: the leg, 0.1 m out on
  // x at the start, moves at v + w x r.
  for (int k = 1; k <= 60; ++k) {
    ASSERT_TRUE(
        w.SetKinematicPose(hand, Rotated(At(0, 0.2 * k / 240.0, 2), k / 240.0, Eigen::Vector3d::UnitZ()))
            .ok());
    w.Step();
  }
  const double a = 60 / 240.0;
  const Eigen::Vector3d r(0.1 * std::cos(a), 0.1 * std::sin(a), 0);
  const Eigen::Vector3d want = Eigen::Vector3d(0, 0.2, 0) + Eigen::Vector3d(0, 0, 1).cross(r);
  ASSERT_TRUE(w.Detach(leg).ok());
  const Velocity v = w.VelocityOf(leg);
  EXPECT_LT((v.linear - want).norm(), 2e-3) << v.linear.transpose();
  EXPECT_NEAR(v.angular.z(), 1.0, 1e-4);
}

TEST(PhysicsWorld, AttachAndDetachCheckTheirPreconditions) {
  PhysicsWorld w{PhysicsConfig{}};
  const BodyId table = Add(w, WorkTableSpec(kTable));
  const BodyId hand = Add(w, Capsule("hand_r", 0.04, 0.05, At(0, 0, 2)));
  const BodyId top = Add(w, TabletopSpec(kSmall, At(0.5, 0, 1.5)));
  const BodyId leg = Add(w, LegSpec(kSmall, At(0.8, 0, 1.5), "leg1"));
  EXPECT_EQ(w.Attach(table, hand, Pose::Identity()).code(), Code::kFailedPrecondition);
  EXPECT_EQ(w.Attach(hand, top, Pose::Identity()).code(), Code::kFailedPrecondition);
  EXPECT_EQ(w.Attach(leg, leg, Pose::Identity()).code(), Code::kInvalidArgument);
  EXPECT_EQ(w.Detach(leg).code(), Code::kFailedPrecondition);
  EXPECT_EQ(w.SetKinematicPose(leg, At(0, 0, 0)).code(), Code::kInvalidArgument);
  EXPECT_EQ(w.Detach(leg).ToString(), "failed_precondition: Detach 'leg1': it is not held");
  // A leg screwed into the tabletop the robot holds: holders before what they hold.
  ASSERT_TRUE(w.Attach(top, hand, At(0, 0, -0.06)).ok());
  ASSERT_TRUE(w.Attach(leg, top, LegInTop(kSmall, 0)).ok());
  EXPECT_EQ(w.Attach(leg, hand, Pose::Identity()).code(), Code::kFailedPrecondition);
  EXPECT_EQ(w.Attach(top, leg, Pose::Identity()).code(), Code::kFailedPrecondition);
  ASSERT_TRUE(w.SetKinematicPose(hand, At(0.3, 0.2, 1.8)).ok());
  w.Step(3);
  // Socket 0 is at (+0.25, +0.15, -0.015) in the top; the leg's centre 0.2 m below it.
  const Eigen::Vector3d want(0.3 + 0.25, 0.2 + 0.15, 1.8 - 0.06 - 0.015 - 0.2);
  EXPECT_LT((w.PoseOf(leg).translation() - want).norm(), 1e-5);
}

TEST(PhysicsWorld, AddBodyRejectsBadSpecs) {
  PhysicsWorld w{PhysicsConfig{}};
  Add(w, WorkTableSpec(kTable));
  EXPECT_EQ(w.AddBody(WorkTableSpec(kTable)).status().code(), Code::kInvalidArgument);
  BodySpec s = LegSpec(kSmall, At(0, 0, 1), "");
  EXPECT_EQ(w.AddBody(s).status().code(), Code::kInvalidArgument);
  s.name = "leg1";
  s.shape.radius = 0;
  EXPECT_EQ(w.AddBody(s).status().code(), Code::kInvalidArgument);
  s = LegSpec(kSmall, At(0, 0, 1), "leg1");
  s.mass_kg = -1;
  EXPECT_EQ(w.AddBody(s).status().code(), Code::kInvalidArgument);
  s = LegSpec(kSmall, At(0, 0, 1), "leg1");
  s.pose.linear()(0, 0) = 2;
  EXPECT_EQ(w.AddBody(s).status().code(), Code::kInvalidArgument);
  EXPECT_EQ(w.BodyCount(), 1u);
  const Status rate = PhysicsWorld::ValidateConfig(PhysicsConfig{.rate_hz = 0});
  EXPECT_EQ(rate.code(), Code::kInvalidArgument);
  EXPECT_EQ(rate.message(), "physics: rate_hz: 1..100000");
  EXPECT_TRUE(PhysicsWorld::ValidateConfig(PhysicsConfig{}).ok());
}

TEST(PhysicsWorld, RayCastHitsTheFirstSurface) {
  PhysicsWorld w{PhysicsConfig{}};
  const BodyId table = Add(w, WorkTableSpec(kTable));
  const BodyId leg = Add(w, LegSpec(kSmall, At(0.5, 0, kTop + kLegH), "leg1"));
  std::optional<RayHit> h = w.RayCast({0.5, 0, 2}, {0.5, 0, 0});
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->body, leg);
  EXPECT_NEAR(h->point.z(), kTop + kSmall.leg_length, 5e-4);  // GJK ray on a cylinder
  EXPECT_NEAR(h->fraction, (2 - kTop - kSmall.leg_length) / 2, 3e-4);
  h = w.RayCast({0.5, 0, 2}, {0.5, 0, 0}, leg);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->body, table);
  EXPECT_NEAR(h->point.z(), kTop, 1e-4);
  EXPECT_GT(h->normal.z(), 0.999);
  EXPECT_FALSE(w.RayCast({0.5, 0, 2}, {0.5, 0, 1.5}).has_value());
}

// ---- Determinism --------------------------------------------------------------------------

// The table cell in motion: the work table, the tabletop, four legs (two standing, two
// lying), a robot arm of capsules sweeping over them and a forearm that knocks a leg.
// `order` permutes the AddBody calls; `nudge` moves leg2's start.
struct Busy {
  std::vector<BodySpec> specs;
  std::vector<BodyId> arm;
};
Busy BusyScene(double nudge) {
  Busy b;
  b.specs.push_back(WorkTableSpec(kTable));
  b.specs.push_back(TabletopSpec(kSmall, At(0.45, -0.1, kTop + 0.015 + 0.002)));
  b.specs.push_back(LegSpec(kSmall, At(0.85, 0.25, kTop + kLegH + 0.01), "leg1"));
  b.specs.push_back(LegSpec(kSmall, At(0.75 + nudge, 0.25, kTop + kLegH + 0.01), "leg2"));
  b.specs.push_back(LegSpec(
      kSmall, Rotated(At(0.9, -0.15, kTop + 0.03), kPi / 2, Eigen::Vector3d::UnitX()), "leg3"));
  b.specs.push_back(LegSpec(
      kSmall, Rotated(At(1.0, -0.15, kTop + 0.03), kPi / 2, Eigen::Vector3d::UnitX()), "leg4"));
  for (int i = 0; i < 4; ++i) {
    b.specs.push_back(Capsule("robot_link" + std::to_string(i), 0.04, 0.06, At(0, 0, 1.5)));
  }
  b.specs.push_back(Capsule("forearm_l", 0.03, 0.1, At(1.2, 0.25, kTop + 0.3)));
  return b;
}
// The kinematic bodies' poses at step k.
Pose ArmLink(int i, int k) {
  const double t = k / 240.0;
  return Rotated(At(0.3 + 0.1 * i + 0.2 * std::sin(t), 0.1 * std::cos(1.3 * t + i), kTop + 0.08 + 0.05 * i),
                 0.5 * t + i, Eigen::Vector3d(1, 1, 0));
}
Pose Forearm(int k) {
  const double x = std::max(0.6, 1.2 - 0.6 * k / 240.0);
  return Rotated(At(x, 0.25, kTop + 0.3), kPi / 2, Eigen::Vector3d::UnitX());
}

class Cell {
 public:
  explicit Cell(double nudge = 0, bool reversed = false) : w_(PhysicsConfig{}) {
    Busy b = BusyScene(nudge);
    std::vector<size_t> idx(b.specs.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = reversed ? idx.size() - 1 - i : i;
    for (size_t i : idx) Add(w_, b.specs[i]);
  }
  // Drives the kinematic bodies for step k + 1 and steps.
  void Step() {
    const int k = static_cast<int>(w_.StepCount()) + 1;
    for (int i = 0; i < 4; ++i) {
      EXPECT_TRUE(w_.SetKinematicPose(*w_.Find("robot_link" + std::to_string(i)), ArmLink(i, k)).ok());
    }
    EXPECT_TRUE(w_.SetKinematicPose(*w_.Find("forearm_l"), Forearm(k)).ok());
    // The last link picks leg4 up at step 200 and lets it go at step 700.
    if (k == 200) {
      EXPECT_TRUE(w_.AttachAsIs(*w_.Find("leg4"), *w_.Find("robot_link3")).ok());
    }
    if (k == 700) {
      EXPECT_TRUE(w_.Detach(*w_.Find("leg4")).ok());
    }
    w_.Step();
  }
  PhysicsWorld& w() { return w_; }

 private:
  PhysicsWorld w_;
};

uint64_t BusyHashAfter(int steps) {
  Cell c;
  for (int i = 0; i < steps; ++i) c.Step();
  return c.w().StateHash();
}

TEST(PhysicsDeterminism, TwoIdenticalWorldsGiveEqualHashesAtEveryStep) {
  Cell a, b, nudged(1e-4);
  EXPECT_EQ(a.w().StateHash(), b.w().StateHash());
  EXPECT_NE(a.w().StateHash(), nudged.w().StateHash());
  int differing = 0;
  for (int i = 0; i < 2000; ++i) {
    a.Step();
    b.Step();
    nudged.Step();
    ASSERT_EQ(a.w().StateHash(), b.w().StateHash()) << "step " << i + 1;
    if (a.w().StateHash() != nudged.w().StateHash()) ++differing;
  }
  EXPECT_EQ(differing, 2000);
  // The scene did move: the forearm knocked leg2 over.
  EXPECT_GT(TiltDeg(a.w().PoseOf(*a.w().Find("leg2"))), 60);
}

TEST(PhysicsDeterminism, TheOrderOfAddBodyCallsDoesNotChangeTheResult) {
  Cell a, r(0, /*reversed=*/true);
  EXPECT_EQ(a.w().SceneFingerprint(), r.w().SceneFingerprint());
  EXPECT_NE(*a.w().Find("leg1"), *r.w().Find("leg1"));  // other ids, same bodies
  for (int i = 0; i < 1000; ++i) {
    a.Step();
    r.Step();
    ASSERT_EQ(a.w().StateHash(), r.w().StateHash()) << "step " << i + 1;
  }
}

// Run by FreshProcessGivesTheSameHash in a child process of this binary.
TEST(PhysicsDeterminism, PrintBusyHash) {
  if (std::getenv("HRC_PHYSICS_PRINT_HASH") == nullptr) GTEST_SKIP() << "run by the next test";
  std::printf("busy_hash=%016llx\n", static_cast<unsigned long long>(BusyHashAfter(900)));
}

TEST(PhysicsDeterminism, FreshProcessGivesTheSameHash) {
  const uint64_t here = BusyHashAfter(900);
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  ASSERT_GT(len, 0);
  self[len] = '\0';
  const std::string cmd = std::string("HRC_PHYSICS_PRINT_HASH=1 '") + self +
                          "' --gtest_filter=PhysicsDeterminism.PrintBusyHash 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  const size_t at = out.find("busy_hash=");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_EQ(std::strtoull(out.c_str() + at + 10, nullptr, 16), here) << out;
}

TEST(PhysicsSnapshot, RestoredWorldSteppingOnMatchesTheOriginal) {
  Cell a;
  for (int i = 0; i < 300; ++i) a.Step();  // leg4 is held by robot_link3 now
  const std::vector<uint8_t> snap = a.w().Snapshot();
  // Another world of the same scene, its bodies added in another order and started elsewhere.
  Cell b(0.05, /*reversed=*/true);
  ASSERT_EQ(b.w().SceneFingerprint(), a.w().SceneFingerprint());
  for (int i = 0; i < 10; ++i) b.Step();
  ASSERT_TRUE(b.w().Restore(snap).ok());
  EXPECT_EQ(b.w().StepCount(), 300);
  EXPECT_EQ(b.w().StateHash(), a.w().StateHash());
  EXPECT_EQ(b.w().HolderOf(*b.w().Find("leg4")), b.w().Find("robot_link3"));
  for (int i = 0; i < 600; ++i) {  // through the Detach at step 700
    a.Step();
    b.Step();
    ASSERT_EQ(a.w().StateHash(), b.w().StateHash()) << "step " << 301 + i;
  }
  EXPECT_FALSE(a.w().HolderOf(*a.w().Find("leg4")).has_value());
  // A snapshot of the restored world is the same bytes as the original's.
  EXPECT_EQ(a.w().Snapshot(), b.w().Snapshot());
}

TEST(PhysicsSnapshot, RestoreRefusesForeignTruncatedAndCorruptBytes) {
  Cell a;
  for (int i = 0; i < 50; ++i) a.Step();
  std::vector<uint8_t> snap = a.w().Snapshot();
  const uint64_t before = a.w().StateHash();
  std::vector<uint8_t> bad = snap;
  bad[bad.size() / 2] ^= 0x01;
  const Status corrupt = a.w().Restore(bad);
  EXPECT_EQ(corrupt.code(), Code::kDataLoss);
  EXPECT_EQ(corrupt.message(), "Restore: checksum mismatch (truncated or corrupt)");
  bad.assign(snap.begin(), snap.begin() + static_cast<long>(snap.size() - 9));
  EXPECT_EQ(a.w().Restore(bad).code(), Code::kDataLoss);
  EXPECT_EQ(a.w().Restore({1, 2, 3}).code(), Code::kInvalidArgument);
  Cell other;
  Add(other.w(), LegSpec(kSmall, At(0, 0, 1), "leg5"));
  EXPECT_EQ(other.w().Restore(snap).code(), Code::kFailedPrecondition);
  EXPECT_EQ(a.w().StateHash(), before);
  EXPECT_EQ(a.w().StepCount(), 50);
}

TEST(PhysicsTime, AdvanceToStepsWholeStepsAndKeepsTheRemainder) {
  PhysicsWorld w{PhysicsConfig{}};  // 240 Hz: a step is 4166666.67 ns
  Add(w, WorkTableSpec(kTable));
  Add(w, LegSpec(kSmall, At(0.5, 0, kTop + 0.3), "leg1"));
  EXPECT_EQ(w.StepNs(1), 4166666);
  EXPECT_EQ(w.StepNs(240), 1'000'000'000);
  Result<int64_t> n = w.AdvanceTo(10'000'000);  // 2.4 steps
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 2);
  n = w.AdvanceTo(12'500'000);  // 3.0 steps: the 1.67 ms left over above makes the third
  EXPECT_EQ(*n, 1);
  EXPECT_EQ(*w.AdvanceTo(12'500'000), 0);
  EXPECT_EQ(*w.AdvanceTo(1'000'000'000), 237);
  EXPECT_EQ(w.StepCount(), 240);
  const Status back = w.AdvanceTo(999'999'999).status();
  EXPECT_EQ(back.code(), Code::kInvalidArgument);
  EXPECT_EQ(back.message(), "AdvanceTo: 999999999 ns is before the last call's 1000000000 ns");

  // Odd increments and whole steps give the same world.
  PhysicsWorld s{PhysicsConfig{}};
  Add(s, WorkTableSpec(kTable));
  Add(s, LegSpec(kSmall, At(0.5, 0, kTop + 0.3), "leg1"));
  s.Step(240);
  EXPECT_EQ(s.StateHash(), w.StateHash());
  int64_t t = 0, total = 0;
  PhysicsWorld v{PhysicsConfig{.rate_hz = 1000}};
  Add(v, LegSpec(kSmall, At(0.5, 0, kTop + 0.3), "leg1"));
  for (int i = 0; i < 100; ++i) {
    t += 1'300'001;  // 1.3 steps each
    total += *v.AdvanceTo(t);
  }
  EXPECT_EQ(total, 130'000'100 / 1'000'000);
  EXPECT_EQ(v.StepCount(), 130);
}

}  // namespace
}  // namespace hrc::sim
