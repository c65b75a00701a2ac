#include "sim/table/person.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace hrc::sim {
namespace {

constexpr int64_t kS = 1'000'000'000;

TEST(MinJerk, StartsStopsAndPassesTheMiddleAtHalfTime) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 2, -1);
  EXPECT_TRUE(MinJerk(a, b, 0).isApprox(a));
  EXPECT_TRUE(MinJerk(a, b, 1).isApprox(b));
  EXPECT_TRUE(MinJerk(a, b, 0.5).isApprox((a + b) / 2));  // s(1/2) = 1/2 by symmetry
  // s(0.25) = 10/64 - 15/256 + 6/1024 = 0.103515625
  EXPECT_NEAR(MinJerk(a, b, 0.25).x(), 0.103515625, 1e-12);
  // Zero velocity at both ends, and the peak speed 1.875 x the mean at the middle.
  // (A straight-line profile would move at the mean speed |b - a| = 2.45 there.)
  double h = 1e-3;
  EXPECT_LT((MinJerk(a, b, h) - a).norm() / h, 1e-4);
  EXPECT_LT((b - MinJerk(a, b, 1 - h)).norm() / h, 1e-4);
  h = 1e-6;
  const double mid = (MinJerk(a, b, 0.5 + h) - MinJerk(a, b, 0.5 - h)).norm() / (2 * h);
  EXPECT_NEAR(mid, 1.875 * (b - a).norm(), 1e-5);
  EXPECT_TRUE(MinJerk(a, b, 1.7).isApprox(b));  // clamped
}

TEST(HandPath, HoldsMovesAndQueuesInTimeOrder) {
  HandPath p(Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(p.EndTime(), 0);
  EXPECT_FALSE(p.Moving(0));
  const int64_t end1 = p.MoveTo(1 * kS, 2 * kS, Eigen::Vector3d(1, 0, 1));
  EXPECT_EQ(end1, 3 * kS);
  // A move asked to start before the previous ends starts when it ends.
  const int64_t end2 = p.MoveTo(2 * kS, 1 * kS, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(end2, 4 * kS);
  EXPECT_TRUE(p.At(0).isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(p.At(1 * kS).isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(p.At(2 * kS).isApprox(Eigen::Vector3d(0.5, 0, 1)));
  EXPECT_TRUE(p.At(3 * kS).isApprox(Eigen::Vector3d(1, 0, 1)));
  EXPECT_TRUE(p.At(3 * kS + kS / 2).isApprox(Eigen::Vector3d(1, 0.5, 1)));
  EXPECT_TRUE(p.At(10 * kS).isApprox(Eigen::Vector3d(1, 1, 1)));
  EXPECT_FALSE(p.Moving(kS / 2));
  EXPECT_TRUE(p.Moving(1 * kS));
  EXPECT_TRUE(p.Moving(3 * kS));
  EXPECT_FALSE(p.Moving(4 * kS));
}

TEST(HandPath, StopAtFreezesTheHandWhereItIs) {
  HandPath p(Eigen::Vector3d(0, 0, 0));
  p.MoveTo(0, 2 * kS, Eigen::Vector3d(2, 0, 0));
  p.MoveTo(2 * kS, 2 * kS, Eigen::Vector3d(2, 2, 0));
  p.StopAt(1 * kS);
  EXPECT_TRUE(p.At(1 * kS).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(p.At(5 * kS).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_FALSE(p.Moving(1 * kS));
  EXPECT_EQ(p.EndTime(), 1 * kS);
  // And it can move on from there.
  p.MoveTo(6 * kS, kS, Eigen::Vector3d(1, 1, 0));
  EXPECT_TRUE(p.At(7 * kS).isApprox(Eigen::Vector3d(1, 1, 0)));
}

TEST(Arm, ReachesATargetWithBothLinksAtTheirLengthsAndTheElbowDown) {
  PersonBody body;
  const Eigen::Vector3d target(0.95, 0.0, 1.05);  // above the table in front of the person
  for (Side side : {Side::kLeft, Side::kRight}) {
    const ArmPose arm = SolveArm(body, side, target);
    EXPECT_TRUE(arm.reachable);
    EXPECT_TRUE(arm.wrist.isApprox(target, 1e-9));
    EXPECT_NEAR((arm.elbow - arm.shoulder).norm(), body.upper_arm, 1e-9);
    EXPECT_NEAR((arm.wrist - arm.elbow).norm(), body.forearm, 1e-9);
    EXPECT_NEAR((arm.tip - arm.wrist).norm(), body.hand_length, 1e-9);
    // The elbow is below the shoulder-wrist line's midpoint (elbow down).
    EXPECT_LT(arm.elbow.z(), (arm.shoulder.z() + arm.wrist.z()) / 2);
  }
  // The left shoulder is on the person's left: facing -x, that is -y.
  EXPECT_LT(Shoulder(body, Side::kLeft).y(), 0);
  EXPECT_GT(Shoulder(body, Side::kRight).y(), 0);
  EXPECT_NEAR(Shoulder(body, Side::kLeft).z(), body.shoulder_height, 1e-12);
}

TEST(Arm, AnUnreachableTargetIsReportedAndTheArmStretchesTowardsIt) {
  PersonBody body;
  const Eigen::Vector3d far(0.0, 0.0, 0.8);  // over a metre away, at the robot
  const ArmPose arm = SolveArm(body, Side::kRight, far);
  EXPECT_FALSE(arm.reachable);
  const Eigen::Vector3d s = Shoulder(body, Side::kRight);
  EXPECT_NEAR((arm.wrist - s).norm(), body.upper_arm + body.forearm, 1e-5);
  EXPECT_GT((arm.wrist - s).normalized().dot((far - s).normalized()), 1 - 1e-9);
}

TEST(Body, SevenCapsulesWithTheGlovesOnTheHands) {
  PersonBody body;
  const auto l = SolveArm(body, Side::kLeft, Eigen::Vector3d(0.9, -0.2, 0.9));
  const auto r = SolveArm(body, Side::kRight, Eigen::Vector3d(0.9, 0.2, 0.9));
  const auto caps = BodyCapsules(body, l, r);
  ASSERT_EQ(caps.size(), 7u);
  int gloves = 0;
  for (const auto& c : caps) {
    if (c.name == "left_hand" || c.name == "right_hand") {
      EXPECT_EQ(c.rgb, body.glove_rgb);
      ++gloves;
    }
  }
  EXPECT_EQ(gloves, 2);
  EXPECT_EQ(caps[3].name, "left_hand");
  EXPECT_TRUE(caps[3].a.isApprox(l.wrist));
  EXPECT_TRUE(caps[3].b.isApprox(l.tip));
}

TEST(Behaviour, EveryLegOrderOccursAndEachIsAPermutation) {
  std::set<std::array<int, 4>> seen;
  for (uint64_t seed = 1; seed <= 600; ++seed) {
    auto order = Behaviour({}, seed).PositionOrder();
    auto sorted = order;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sorted, (std::array<int, 4>{0, 1, 2, 3})) << "seed " << seed;
    seen.insert(order);
  }
  EXPECT_EQ(seen.size(), 24u);
}

TEST(Behaviour, ChoicesFollowTheirProbabilitiesAndOnlyFirstTriesFail) {
  BehaviourConfig cfg;
  int bad = 0, far = 0, fails = 0;
  const int n = 4000;
  for (uint64_t seed = 1; seed <= n; ++seed) {
    Behaviour b(cfg, seed);
    bad += b.BadPutdown(0);
    far += b.FarLeg();
    fails += b.AttachFails(2, 0);
    EXPECT_FALSE(b.BadPutdown(1));
    EXPECT_FALSE(b.AttachFails(2, 1));
    const int64_t t = b.AttachNs(1, 0);
    EXPECT_GE(t, static_cast<int64_t>(cfg.attach_min_s * 1e9));
    EXPECT_LE(t, static_cast<int64_t>(cfg.attach_max_s * 1e9));
    EXPECT_GE(b.FarLegIndex(), 0);
    EXPECT_LE(b.FarLegIndex(), 3);
  }
  EXPECT_NEAR(bad / double(n), cfg.p_bad_putdown, 0.03);
  EXPECT_NEAR(far / double(n), cfg.p_far_leg, 0.03);
  EXPECT_NEAR(fails / double(n), cfg.p_fail_attach, 0.03);
}

TEST(Behaviour, TheSameSeedDecidesTheSame) {
  Behaviour a({}, 42), b({}, 42), c({}, 43);
  EXPECT_EQ(a.PositionOrder(), b.PositionOrder());
  EXPECT_EQ(a.AttachNs(0, 0), b.AttachNs(0, 0));
  EXPECT_EQ(a.ReactNs("rotate", 1), b.ReactNs("rotate", 1));
  bool any_differs = a.PositionOrder() != c.PositionOrder() ||
                     a.AttachNs(0, 0) != c.AttachNs(0, 0) ||
                     a.ReachNs("leg", 0) != c.ReachNs("leg", 0);
  EXPECT_TRUE(any_differs);
}

}  // namespace
}  // namespace hrc::sim
