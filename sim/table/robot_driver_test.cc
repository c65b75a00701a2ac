#include "sim/table/robot_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "sim/table/table_scene.h"

namespace hrc::sim {
namespace {

class RobotDriverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* dir = std::getenv("HRC_SOURCE_DIR");
    TableSceneConfig cfg;
    cfg.urdf = std::string(dir ? dir : ".") + "/config/robots/hiro.urdf";
    cfg.noise = false;
    auto s = TableScene::Create(cfg);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    scene_ = std::move(*s);
  }
  Eigen::Isometry3d TopAt(double x, double y, double yaw) const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(x, y, scene_->config().work_table.TopZ() + 0.015);
    t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return t;
  }
  HoldPlan Plan(const Eigen::Isometry3d& top) const {
    return PlanHold(scene_->robot(), scene_->robot_q(), top, scene_->config().small_table);
  }
  std::unique_ptr<TableScene> scene_;
};

TEST_F(RobotDriverTest, BothArmsReachTheNearEdgeOfTheTabletopWhereItLies) {
  const Eigen::Isometry3d top = scene_->physics().PoseOf(scene_->tabletop());
  const HoldPlan p = Plan(top);
  ASSERT_TRUE(p.feasible) << p.why;
  // The edge nearest the robot (at the origin): x = centre - 0.3 (the tabletop is 0.6 long
  // along x), the grasps 0.12 m either side of its middle, the left one on the robot's left.
  const double edge_x = top.translation().x() - 0.3;
  EXPECT_NEAR(p.left_target.translation().x(), edge_x, 1e-9);
  EXPECT_NEAR(p.right_target.translation().x(), edge_x, 1e-9);
  EXPECT_NEAR(p.left_target.translation().y(), 0.12, 1e-9);
  EXPECT_NEAR(p.right_target.translation().y(), -0.12, 1e-9);
  EXPECT_NEAR(p.left_target.translation().z(), top.translation().z(), 1e-9);
  // The joints found put the grasp frames there, approaching along +x.
  const auto& m = scene_->robot();
  const Eigen::Isometry3d l = *m.FramePose(p.q_grasp, kLeftGraspFrame);
  const Eigen::Isometry3d r = *m.FramePose(p.q_grasp, kRightGraspFrame);
  EXPECT_LT((l.translation() - p.left_target.translation()).norm(), 1e-4);
  EXPECT_LT((r.translation() - p.right_target.translation()).norm(), 1e-4);
  EXPECT_GT(l.linear().col(2).x(), 0.999);
  // The approach stops 0.08 m short, straight back along the edge's normal.
  const Eigen::Isometry3d la = *m.FramePose(p.q_approach, kLeftGraspFrame);
  EXPECT_LT((la.translation() - (p.left_target.translation() - Eigen::Vector3d(0.08, 0, 0))).norm(),
            1e-4);
  // Within the joints' limits, the rest of q (neck, waist) as it was.
  EXPECT_TRUE(m.Clamp(p.q_grasp).isApprox(p.q_grasp));
  EXPECT_EQ(p.q_grasp[static_cast<Eigen::Index>(kHeadPitch)],
            scene_->robot_q()[static_cast<Eigen::Index>(kHeadPitch)]);
}

TEST_F(RobotDriverTest, ATurnedTabletopIsHeldByTheEdgeThatNowFacesTheRobot) {
  const HoldPlan p = Plan(TopAt(0.6, 0.0, M_PI / 2));  // its 0.4 m side along x now
  ASSERT_TRUE(p.feasible) << p.why;
  EXPECT_NEAR(p.left_target.translation().x(), 0.6 - 0.2, 1e-9);
  EXPECT_NEAR(p.left_target.translation().y(), 0.12, 1e-9);
}

TEST_F(RobotDriverTest, ATabletopPutDownTooFarHasNoFeasibleGrasp) {
  const HoldPlan p = Plan(TopAt(0.95, 0.0, 0.0));  // near edge 0.65 m from the robot
  EXPECT_FALSE(p.feasible);
  EXPECT_NE(p.why.find("arm cannot reach its grasp point"), std::string::npos) << p.why;
}

TEST_F(RobotDriverTest, TheMotionEndsAtTheGraspAtRestWithinTheLimits) {
  const HoldPlan p = Plan(scene_->physics().PoseOf(scene_->tabletop()));
  ASSERT_TRUE(p.feasible) << p.why;
  auto tr = PlanMotion(scene_->robot(), {scene_->robot_q(), p.q_approach, p.q_grasp});
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  EXPECT_GT(tr->duration(), 0.5);
  EXPECT_LT(tr->duration(), 10.0);
  Eigen::VectorXd v;
  const Eigen::VectorXd end = tr->Position(tr->duration(), &v);
  EXPECT_TRUE(end.isApprox(p.q_grasp));
  EXPECT_LT(v.norm(), 1e-12);
  const Eigen::VectorXd vmax = scene_->robot().VelocityLimits();
  for (double t = 0; t < tr->duration(); t += 0.01) {
    tr->Position(t, &v);
    ASSERT_TRUE((v.cwiseAbs().array() <= vmax.array() * (1 + 1e-9)).all()) << "t " << t;
  }
  // The scene follows it: the left palm arrives at the grasp point.
  ASSERT_TRUE(scene_->SetRobot(end).ok());
  const Eigen::Isometry3d l = *scene_->robot().FramePose(scene_->robot_q(), kLeftGraspFrame);
  EXPECT_LT((l.translation() - p.left_target.translation()).norm(), 1e-4);
}

}  // namespace
}  // namespace hrc::sim
