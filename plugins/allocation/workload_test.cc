// plugins/allocation/workload_test.cc — Eq. 4 calibration, Eq. 5 and the excess variant
// against hand-integrated piecewise-constant energies.
#include "plugins/allocation/workload.h"

#include <gtest/gtest.h>

#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

TEST(Workload, CalibrationPutsEveryJointAtItsEdgeAtHalf) {
  WorkloadModel m = Calibrate(DefaultCalibration());
  JointAngles edge = {{"trunk", 60},          {"neck", 20},        {"shoulder_left", 90},
                      {"shoulder_right", 90}, {"elbow_left", 100}, {"elbow_right", 60},
                      {"wrist_left", 15},     {"wrist_right", -15}};
  EXPECT_NEAR(*Energy(m, edge), 0.5, 1e-12);
  EXPECT_NEAR(*Energy(m, {}), 0.0, 1e-15);  // everything at rest
  // Only the trunk at 30 deg: 1/8 of 0.5 times (30/60)^2.
  EXPECT_NEAR(*Energy(m, {{"trunk", 30}}), 0.0625 * 0.25, 1e-12);
  EXPECT_FALSE(Energy(m, {{"knee", 10}}).ok());
}

TEST(Workload, ConfigCalibrationMatchesDefault) {
  auto cell = LoadCell(testing::ConfigDir(), "crusher");
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  WorkloadModel d = Calibrate(DefaultCalibration());
  ASSERT_EQ(cell->workload.stiffness.size(), d.stiffness.size());
  for (const auto& [j, k] : d.stiffness) EXPECT_NEAR(cell->workload.stiffness.at(j), k, 1e-15) << j;
}

TEST(Workload, Eq5AsPrintedHandIntegrated) {
  WorkloadParams p;
  p.limit = 0.4;
  WorkloadState s;
  EXPECT_FALSE(OverLimitEq5(s));  // W(0) = 0: not over
  s = Advance(s, 0.5, 10, p);     // int = 10 * 0.1 = 1
  EXPECT_NEAR(s.eq5_integral, 1.0, 1e-12);
  EXPECT_NEAR(Eq5(s), 0.1, 1e-12);
  EXPECT_TRUE(OverLimitEq5(s));
  s = Advance(s, 0.0, 10, p);  // int = 1 - 4 = -3; W = -3/20; crossing at 12.5 s
  EXPECT_NEAR(Eq5(s), -0.15, 1e-12);
  EXPECT_FALSE(OverLimitEq5(s));
  EXPECT_NEAR(s.time_over_eq5_s, 12.5, 1e-12);
  EXPECT_NEAR(s.eq5_peak, 0.1, 1e-12);
}

TEST(Workload, ExcessVariantHandIntegrated) {
  WorkloadParams p;
  p.limit = 0.4;
  p.recovery_rate = 0.5;
  p.excess_cap = 0.5;
  WorkloadState s = Advance({}, 0.5, 10, p);  // X = 1.0, above 0.5 from t = 5
  EXPECT_NEAR(s.excess, 1.0, 1e-12);
  EXPECT_NEAR(s.time_over_excess_s, 5.0, 1e-12);
  EXPECT_TRUE(OverLimitExcess(s, p));
  s = Advance(s, 0.0, 10, p);  // recovers at 0.5 * 0.4 = 0.2/s: 0.5 reached after 2.5 s, 0 after 5
  EXPECT_NEAR(s.excess, 0.0, 1e-12);
  EXPECT_NEAR(s.time_over_excess_s, 7.5, 1e-12);
  EXPECT_NEAR(s.peak_excess, 1.0, 1e-12);
  // Below the limit nothing accumulates, unlike Eq. 5 which credits it.
  WorkloadState q = Advance({}, 0.2, 10, p);
  EXPECT_EQ(q.excess, 0.0);
  EXPECT_LT(Eq5(q), 0.0);
}

}  // namespace
}  // namespace hrc::alloc
