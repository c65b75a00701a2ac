// sim/robot/robot_test.cc — the model of config/robots/hiro.urdf against figures computed
// by hand from the joint origins written there (sim/robot/README.md), IK round trips from
// seeded configurations, and the trajectories' limits and endpoints sampled densely.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hrc/status.hpp"
#include "sim/draw/draw.h"
#include "sim/robot/ik.h"
#include "sim/robot/robot_model.h"
#include "sim/robot/trajectory.h"

namespace hrc::sim {
namespace {

std::string UrdfPath() {
  const char* root = std::getenv("HRC_SOURCE_DIR");
  return std::string(root != nullptr ? root : ".") + "/config/robots/hiro.urdf";
}

std::string UrdfText() {
  std::ifstream in(UrdfPath());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const RobotModel& Hiro() {
  static const RobotModel* model = [] {
    Result<RobotModel> r = RobotModel::Load(UrdfPath());
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
      std::abort();
    }
    return new RobotModel(std::move(r).value());
  }();
  return *model;
}

// Rotations written out by hand (not Eigen's AngleAxis, which the model uses).
Eigen::Matrix3d Rx(double t) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t);
  return m;
}
Eigen::Matrix3d Ry(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), 0, std::sin(t), 0, 1, 0, -std::sin(t), 0, std::cos(t);
  return m;
}
Eigen::Matrix3d Rz(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t), 0, 0, 0, 1;
  return m;
}

// The SplitMix64 stream (sim/draw), and a uniform double in [lo, hi) from its top 53 bits.
struct Rng {
  uint64_t s;
  uint64_t Next() { return SplitMixNext(s); }
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(Next() >> 11) * 0x1.0p-53;
  }
};

void ExpectNear(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol) {
  EXPECT_LT((got - want).norm(), tol) << "got " << got.transpose() << " want " << want.transpose();
}

Eigen::VectorXd Zero() { return Eigen::VectorXd::Zero(static_cast<Eigen::Index>(Hiro().dof())); }

// ---- the URDF ----

TEST(RobotModelTest, LoadsTheJointsWithTheLimitsWritten) {
  const RobotModel& m = Hiro();
  ASSERT_EQ(m.dof(), 17u);
  int revolute = 0, prismatic = 0;
  for (const Joint& j : m.joints()) {
    if (j.type == JointType::kRevolute) ++revolute;
    if (j.type == JointType::kPrismatic) ++prismatic;
  }
  EXPECT_EQ(revolute, 15);  // waist, neck 2, arms 2 x 6
  EXPECT_EQ(prismatic, 4);  // two fingers per gripper, one of them a mimic
  struct Want {
    const char* name;
    double lower, upper, velocity;
  };
  const Want want[] = {{"CHEST_JOINT0", -2.84489, 2.84489, 1.91986},
                       {"HEAD_JOINT0", -1.22173, 1.22173, 2.61799},
                       {"HEAD_JOINT1", -0.349066, 1.22173, 4.36332},
                       {"LARM_JOINT0", -1.53589, 1.53589, 3.00197},
                       {"LARM_JOINT1", -2.44346, 1.0472, 2.32129},
                       {"LARM_JOINT2", -2.75762, 0, 3.9968},
                       {"LARM_JOINT3", -1.8326, 2.87979, 4.60767},
                       {"LARM_JOINT4", -1.74533, 1.74533, 3.90954},
                       {"LARM_JOINT5", -2.84489, 2.84489, 5.23599},
                       {"RARM_JOINT0", -1.53589, 1.53589, 3.00197},
                       {"RARM_JOINT1", -2.44346, 1.0472, 2.32129},
                       {"RARM_JOINT2", -2.75762, 0, 3.75246},
                       {"RARM_JOINT3", -2.87979, 1.8326, 4.60767},
                       {"RARM_JOINT4", -1.74533, 1.74533, 3.90954},
                       {"RARM_JOINT5", -2.84489, 2.84489, 5.23599},
                       {"LHAND_JOINT", 0, 0.025, 0.05},
                       {"RHAND_JOINT", 0, 0.025, 0.05}};
  for (size_t i = 0; i < 17; ++i) {
    const Joint& j = m.actuated(i);
    EXPECT_EQ(j.name, want[i].name);
    EXPECT_EQ(j.name, kJointOrder[i]);
    EXPECT_EQ(j.limits.lower, want[i].lower) << j.name;
    EXPECT_EQ(j.limits.upper, want[i].upper) << j.name;
    EXPECT_EQ(j.limits.velocity, want[i].velocity) << j.name;
    EXPECT_EQ(j.limits.effort, i < 15 ? 100 : 20) << j.name;
  }
  const AccelerationDefaults a;
  EXPECT_EQ(m.actuated(kWaist).limits.acceleration, a.waist);
  EXPECT_EQ(m.actuated(kHeadPitch).limits.acceleration, a.head);
  EXPECT_EQ(m.actuated(kRightArm + 2).limits.acceleration, a.arm);
  EXPECT_EQ(m.actuated(kLeftHand).limits.acceleration, a.gripper);
  EXPECT_EQ(m.links().front().name, "WAIST");
  EXPECT_EQ(m.links().size(), 23u);
  ASSERT_TRUE(m.LinkIndex(kCameraFrame).has_value());
}

TEST(RobotModelTest, MissingLimitIsAnErrorNamingTheJoint) {
  std::string xml = UrdfText();
  const std::string limit =
      "<limit lower=\"-1.8326\" upper=\"2.87979\" velocity=\"4.60767\" effort=\"100\"/>";
  const size_t at = xml.find(limit);
  ASSERT_NE(at, std::string::npos);
  std::string no_limit = xml;
  no_limit.erase(at, limit.size());
  Result<RobotModel> r = RobotModel::Parse(no_limit, "broken.urdf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Code::kInvalidArgument) << r.status().ToString();
  const std::string message = r.status().message();
  EXPECT_NE(message.find("broken.urdf line "), std::string::npos) << message;
  EXPECT_NE(message.find("joint 'LARM_JOINT3' has no <limit>"), std::string::npos) << message;
  EXPECT_EQ(r.status().ToString().rfind("invalid_argument: broken.urdf line ", 0), 0u)
      << r.status().ToString();

  std::string no_lower = xml;
  no_lower.erase(at + 7, std::string("lower=\"-1.8326\" ").size());
  r = RobotModel::Parse(no_lower, "broken.urdf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Code::kInvalidArgument) << r.status().ToString();
  EXPECT_NE(r.status().message().find("joint 'LARM_JOINT3': <limit> lacks 'lower'"),
            std::string::npos)
      << r.status().message();
}

TEST(RobotModelTest, OtherBrokenFilesAreErrorsNamingWhatIsWrong) {
  const std::string xml = UrdfText();
  std::string renamed = xml;  // the waist joint under another name: not in the joint order
  for (size_t at; (at = renamed.find("\"CHEST_JOINT0\"")) != std::string::npos;) {
    renamed.replace(at, 14, "\"CHEST_JOINTX\"");
  }
  Result<RobotModel> r = RobotModel::Parse(renamed, "x.urdf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Code::kInvalidArgument) << r.status().ToString();
  EXPECT_NE(r.status().message().find("joint 'CHEST_JOINT0' is missing"), std::string::npos)
      << r.status().message();

  r = RobotModel::Parse(xml.substr(0, xml.size() / 2), "cut.urdf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Code::kInvalidArgument) << r.status().ToString();
  EXPECT_NE(r.status().message().find("cut.urdf"), std::string::npos) << r.status().message();

  r = RobotModel::Load("/nonexistent/hiro.urdf");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Code::kNotFound) << r.status().ToString();
  EXPECT_EQ(r.status().message(), "/nonexistent/hiro.urdf: cannot open the URDF");
}

// ---- forward kinematics, by hand from the origins in hiro.urdf ----

// The left shoulder: LARM_JOINT0's origin (0, 0.145, 0.370296), rpy (-0.261799, 0, 0).
const Eigen::Vector3d kLeftShoulder(0, 0.145, 0.370296);
// Sum of the offsets LARM_JOINT2 (0, 0.095, -0.25) + JOINT3 (-0.03, 0, 0) + JOINT4
// (0, 0, -0.235) + JOINT5 (-0.047, 0, -0.09), in the shoulder's frame at q = 0.
const Eigen::Vector3d kShoulderToWrist(-0.077, 0.095, -0.575);
const Eigen::Vector3d kWristToGrasp(0, 0, -0.11);  // LARM_GRASP_JOINT

TEST(ForwardKinematicsTest, ZeroPoseIsTheSumOfTheOrigins) {
  const RobotModel& m = Hiro();
  const Eigen::VectorXd q = Zero();
  const Eigen::Matrix3d r0 = Rx(-0.261799);
  const Eigen::Isometry3d wrist = *m.FramePose(q, "LARM_JOINT5_Link");
  ExpectNear(wrist.translation(), kLeftShoulder + r0 * kShoulderToWrist, 1e-12);
  const Eigen::Isometry3d grasp = *m.FramePose(q, kLeftGraspFrame);
  ExpectNear(grasp.translation(), kLeftShoulder + r0 * (kShoulderToWrist + kWristToGrasp), 1e-12);
  EXPECT_LT((grasp.linear() - r0 * Rx(M_PI)).norm(), 1e-12);
  // By the numbers, c = cos(-0.261799), s = sin(-0.261799): (-0.077, 0.145 + 0.095 c +
  // 0.685 s, 0.370296 + 0.095 s - 0.685 c); the arm hangs 0.686 m below the shoulder.
  ExpectNear(grasp.translation(), Eigen::Vector3d(-0.077, 0.0594722, -0.3159510), 1e-6);

  // The right arm mirrors the left in y.
  const Eigen::Isometry3d rgrasp = *m.FramePose(q, kRightGraspFrame);
  ExpectNear(
      rgrasp.translation(),
      Eigen::Vector3d(grasp.translation().x(), -grasp.translation().y(), grasp.translation().z()),
      1e-12);

  // The camera: HEAD_JOINT0 (0, 0, 0.5695) + HEAD_CAMERA_JOINT (0.11, 0, 0.07), looking
  // along x with its x axis to the robot's right (-y) and y down (-z).
  const Eigen::Isometry3d cam = *m.FramePose(q, kCameraFrame);
  ExpectNear(cam.translation(), Eigen::Vector3d(0.11, 0, 0.6395), 1e-12);
  ExpectNear(cam.linear().col(2), Eigen::Vector3d(1, 0, 0), 1e-12);
  ExpectNear(cam.linear().col(0), Eigen::Vector3d(0, -1, 0), 1e-12);
  ExpectNear(cam.linear().col(1), Eigen::Vector3d(0, 0, -1), 1e-12);
  EXPECT_FALSE(m.FramePose(q, "NO_SUCH_FRAME").has_value());
}

TEST(ForwardKinematicsTest, SingleJointRotationsMatchHandComputedRotations) {
  const RobotModel& m = Hiro();
  const Eigen::Matrix3d r0 = Rx(-0.261799);
  {  // shoulder pitch LARM_JOINT1 (axis y of the shoulder frame) by 0.5
    Eigen::VectorXd q = Zero();
    q[kLeftArm + 1] = 0.5;
    ExpectNear(m.FramePose(q, "LARM_JOINT5_Link")->translation(),
               kLeftShoulder + r0 * Ry(0.5) * kShoulderToWrist, 1e-12);
  }
  {  // elbow LARM_JOINT2 by -1.2: only the part past the elbow turns, about the elbow
    Eigen::VectorXd q = Zero();
    q[kLeftArm + 2] = -1.2;
    const Eigen::Vector3d elbow(0, 0.095, -0.25);
    const Eigen::Vector3d want =
        kLeftShoulder + r0 * (elbow + Ry(-1.2) * (kShoulderToWrist - elbow + kWristToGrasp));
    ExpectNear(m.FramePose(q, kLeftGraspFrame)->translation(), want, 1e-12);
  }
  {  // the waist by 0.7 turns the whole upper body about z through WAIST
    Eigen::VectorXd q = Zero();
    q[kWaist] = 0.7;
    ExpectNear(m.FramePose(q, kCameraFrame)->translation(),
               Rz(0.7) * Eigen::Vector3d(0.11, 0, 0.6395), 1e-12);
  }
  {  // the head pitched down by 0.6: the camera looks down at the table
    Eigen::VectorXd q = Zero();
    q[kHeadPitch] = 0.6;
    const Eigen::Isometry3d cam = *m.FramePose(q, kCameraFrame);
    ExpectNear(cam.translation(),
               Eigen::Vector3d(0, 0, 0.5695) + Ry(0.6) * Eigen::Vector3d(0.11, 0, 0.07), 1e-12);
    ExpectNear(cam.linear().col(2), Eigen::Vector3d(std::cos(0.6), 0, -std::sin(0.6)), 1e-12);
  }
  {  // a base pose moves everything
    RobotModel moved = m;
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    base.translation() = Eigen::Vector3d(1, 2, 0.8);
    moved.set_base_pose(base);
    ExpectNear(moved.FramePose(Zero(), kCameraFrame)->translation(),
               Eigen::Vector3d(1.11, 2, 1.4395), 1e-12);
  }
}

TEST(ForwardKinematicsTest, CapsulesAndGripperOpening) {
  const RobotModel& m = Hiro();
  Eigen::VectorXd q = Zero();
  q[kLeftHand] = 0.02;
  const std::vector<PlacedCapsule> caps = m.Capsules(q);
  EXPECT_EQ(caps.size(), 20u);  // every link but the camera and the grasp frames
  const int chest = *m.LinkIndex("CHEST_JOINT0_Link");
  const int f0 = *m.LinkIndex("LHAND_FINGER0"), f1 = *m.LinkIndex("LHAND_FINGER1");
  const PlacedCapsule *c_chest = nullptr, *c0 = nullptr, *c1 = nullptr;
  for (const PlacedCapsule& c : caps) {
    if (c.link == chest) c_chest = &c;
    if (c.link == f0) c0 = &c;
    if (c.link == f1) c1 = &c;
  }
  ASSERT_TRUE(c_chest && c0 && c1);
  ExpectNear(c_chest->capsule.a, Eigen::Vector3d(0, 0, 0.12), 1e-12);  // 0.23 -/+ 0.22 / 2
  ExpectNear(c_chest->capsule.b, Eigen::Vector3d(0, 0, 0.34), 1e-12);
  EXPECT_EQ(c_chest->capsule.radius, 0.13);
  // Pads 2 q = 0.04 m apart: the finger axes 0.04 + 2 x 0.01 apart along the palm's y.
  const Eigen::Vector3d gap = c0->capsule.a - c1->capsule.a;
  EXPECT_NEAR(gap.norm() - c0->capsule.radius - c1->capsule.radius, 0.04, 1e-12);
  ExpectNear(gap.normalized(), Rx(-0.261799) * Eigen::Vector3d(0, 1, 0), 1e-12);
  // The grasp frame lies midway between the finger segments.
  const Eigen::Vector3d mid = (c0->capsule.a + c0->capsule.b + c1->capsule.a + c1->capsule.b) / 4;
  ExpectNear(mid, m.FramePose(q, kLeftGraspFrame)->translation(), 1e-12);
}

// ---- inverse kinematics ----

Eigen::VectorXd RandomArmPose(Rng& rng, size_t first, double waist) {
  const RobotModel& m = Hiro();
  Eigen::VectorXd q = Zero();
  q[kWaist] = waist;
  for (size_t i = first; i < first + kArmDof; ++i) {
    const JointLimits& l = m.actuated(i).limits;
    const double margin = 0.1 * (l.upper - l.lower);
    q[i] = rng.Uniform(l.lower + margin, l.upper - margin);
  }
  return q;
}

TEST(InverseKinematicsTest, RoundTripFromAnotherSeed) {
  const RobotModel& m = Hiro();
  Rng rng{20240611};
  int solved = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const Arm arm = trial % 2 == 0 ? Arm::kLeft : Arm::kRight;
    const size_t first = arm == Arm::kLeft ? kLeftArm : kRightArm;
    const Eigen::VectorXd q = RandomArmPose(rng, first, rng.Uniform(-0.5, 0.5));
    const Eigen::Isometry3d target =
        *m.FramePose(q, arm == Arm::kLeft ? kLeftGraspFrame : kRightGraspFrame);
    Eigen::VectorXd seed = q;
    for (size_t i = first; i < first + kArmDof; ++i) seed[i] += rng.Uniform(-0.3, 0.3);
    seed = m.Clamp(seed);
    const IkResult r = SolveArmIk(m, arm, target, seed);
    EXPECT_TRUE(r.success) << "trial " << trial << " residual " << r.position_error << " m "
                           << r.orientation_error << " rad after " << r.iterations;
    const Eigen::Isometry3d got =
        *m.FramePose(r.q, arm == Arm::kLeft ? kLeftGraspFrame : kRightGraspFrame);
    EXPECT_LT((got.translation() - target.translation()).norm(), 1e-4) << "trial " << trial;
    EXPECT_LT(Eigen::AngleAxisd(got.linear() * target.linear().transpose()).angle(), 1e-3)
        << "trial " << trial;
    EXPECT_EQ(r.q[kWaist], q[kWaist]);  // held
    for (size_t i = 0; i < m.dof(); ++i) {
      EXPECT_GE(r.q[i], m.actuated(i).limits.lower);
      EXPECT_LE(r.q[i], m.actuated(i).limits.upper);
    }
    solved += r.success ? 1 : 0;
  }
  EXPECT_EQ(solved, 24);
}

TEST(InverseKinematicsTest, WaistMayHelpAndIsDeterministic) {
  const RobotModel& m = Hiro();
  Rng rng{7};
  const Eigen::VectorXd q = RandomArmPose(rng, kLeftArm, 0.4);
  const Eigen::Isometry3d target = *m.FramePose(q, kLeftGraspFrame);
  Eigen::VectorXd seed = q;
  seed[kWaist] = 0.2;
  for (size_t i = kLeftArm; i < kLeftArm + kArmDof; ++i) seed[i] += 0.2;
  seed = m.Clamp(seed);
  IkOptions opt;
  opt.use_waist = true;
  const IkResult a = SolveArmIk(m, Arm::kLeft, target, seed, opt);
  const IkResult b = SolveArmIk(m, Arm::kLeft, target, seed, opt);
  EXPECT_TRUE(a.success) << a.position_error << " " << a.orientation_error;
  EXPECT_NE(a.q[kWaist], 0.2);
  ASSERT_EQ(a.q.size(), b.q.size());
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof(double) * a.q.size()), 0);
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST(InverseKinematicsTest, UnreachableTargetFails) {
  const RobotModel& m = Hiro();
  Eigen::Isometry3d target = *m.FramePose(Zero(), kLeftGraspFrame);
  target.translation() += Eigen::Vector3d(1.5, 0.5, 0);  // the arm reaches ~0.7 m
  const IkResult r = SolveArmIk(m, Arm::kLeft, target, Zero());
  EXPECT_FALSE(r.success);
  EXPECT_GT(r.position_error, 0.5);
  EXPECT_EQ(r.iterations, IkOptions{}.max_iterations);
  for (size_t i = 0; i < m.dof(); ++i) {
    EXPECT_GE(r.q[i], m.actuated(i).limits.lower);
    EXPECT_LE(r.q[i], m.actuated(i).limits.upper);
  }
  EXPECT_TRUE(r.status.ok()) << r.status.ToString();  // unreachable is not bad input
  const IkResult bad = SolveIk(m, "NO_FRAME", {3}, target, Zero());
  EXPECT_EQ(bad.status.code(), Code::kInvalidArgument) << bad.status.ToString();
  EXPECT_EQ(bad.status.message(), "IK: no frame 'NO_FRAME'");
  EXPECT_FALSE(bad.success);
  EXPECT_EQ(SolveIk(m, kLeftGraspFrame, {3}, target, Eigen::VectorXd::Zero(3)).status.code(),
            Code::kInvalidArgument);
}

// ---- trajectories ----

TEST(TrajectoryTest, HandComputedProfiles) {
  Eigen::VectorXd q0(2), q1(2), v(2), a(2);
  q0 << 0, 1;
  q1 << 1, 0.5;  // joint 0: 1 rad; joint 1: -0.5 rad
  v << 1, 1;
  a << 2, 2;
  Result<Trajectory> r = Trajectory::Plan(q0, q1, v, a);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Trajectory& t = r.value();
  EXPECT_DOUBLE_EQ(t.duration(), 1.5);  // 1 / 1 cruising + 1 / 2 for the two ramps
  Eigen::VectorXd vel;
  EXPECT_DOUBLE_EQ(t.Position(0.25, &vel)[0], 0.0625);  // a t² / 2
  EXPECT_DOUBLE_EQ(vel[0], 0.5);
  // Joint 1 covers 0.5 in 1.5 s at a = 2: cruise c = (3 - sqrt(5)) / 2.
  EXPECT_NEAR(t.Position(0.75, &vel)[1], 0.75, 1e-15);  // half way at half time
  EXPECT_NEAR(vel[1], -(3 - std::sqrt(5.0)) / 2, 1e-15);

  q1 << 0.2, 1;  // alone and too short to cruise: 2 sqrt(0.2 / 2)
  EXPECT_NEAR(Trajectory::Plan(q0, q1, v, a).value().duration(), 2 * std::sqrt(0.1), 1e-15);
  v[1] = 0;
  const Status zero_limit = Trajectory::Plan(q0, q1, v, a).status();
  EXPECT_EQ(zero_limit.code(), Code::kInvalidArgument);
  EXPECT_EQ(zero_limit.message(), "trajectory: joint 1: limits must be finite and > 0");
  EXPECT_EQ(Trajectory::Plan(q0, Eigen::VectorXd::Zero(3), v, a).status().code(),
            Code::kInvalidArgument);
}

TEST(TrajectoryTest, NeverExceedsLimitsAndEndsTogether) {
  const RobotModel& m = Hiro();
  const Eigen::VectorXd vmax = m.VelocityLimits(), amax = m.AccelerationLimits();
  Rng rng{99};
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q0 = Zero(), q1 = Zero();
    for (size_t i = 0; i < m.dof(); ++i) {
      q0[i] = rng.Uniform(m.actuated(i).limits.lower, m.actuated(i).limits.upper);
      q1[i] = rng.Uniform(m.actuated(i).limits.lower, m.actuated(i).limits.upper);
    }
    q1[kHeadYaw] = q0[kHeadYaw];  // one joint that does not move
    Result<Trajectory> r = Trajectory::Plan(q0, q1, vmax, amax);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const Trajectory& t = r.value();
    // The duration is the slowest joint's own, by the textbook formula.
    double slowest = 0;
    for (size_t i = 0; i < m.dof(); ++i) {
      const double d = std::abs(q1[i] - q0[i]);
      const double ti = d >= vmax[i] * vmax[i] / amax[i] ? d / vmax[i] + vmax[i] / amax[i]
                                                         : 2 * std::sqrt(d / amax[i]);
      slowest = std::max(slowest, ti);
    }
    EXPECT_NEAR(t.duration(), slowest, 1e-12);
    Eigen::VectorXd vel;
    EXPECT_EQ(t.Position(0, &vel), q0);
    EXPECT_EQ(vel.norm(), 0);
    EXPECT_EQ(t.Position(t.duration(), &vel), q1);
    EXPECT_EQ(vel.norm(), 0);
    const int n = 20000;
    const double h = t.duration() / n;
    Eigen::VectorXd prev_q = q0, prev_v = Eigen::VectorXd::Zero(q0.size());
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd q = t.Position(k * h, &vel);
      for (size_t i = 0; i < m.dof(); ++i) {
        ASSERT_LE(std::abs(vel[i]), vmax[i] * (1 + 1e-12)) << "joint " << i << " step " << k;
        ASSERT_LE(std::abs(vel[i] - prev_v[i]) / h, amax[i] * (1 + 1e-6))
            << "joint " << i << " step " << k;
        // The velocity is the position's derivative: the chord slope lies between the two.
        const double chord = (q[i] - prev_q[i]) / h;
        ASSERT_LE(chord, std::max(vel[i], prev_v[i]) + 1e-9) << "joint " << i << " step " << k;
        ASSERT_GE(chord, std::min(vel[i], prev_v[i]) - 1e-9) << "joint " << i << " step " << k;
      }
      prev_q = q;
      prev_v = vel;
    }
    // All joints end together: each moving joint is still moving just before the end.
    const Eigen::VectorXd late = t.Position(t.duration() * (1 - 1e-3), &vel);
    for (size_t i = 0; i < m.dof(); ++i) {
      if (i == kHeadYaw) {
        EXPECT_EQ(vel[i], 0);
        EXPECT_EQ(late[i], q0[i]);
      } else {
        EXPECT_GT(std::abs(vel[i]), 0) << "joint " << i;
        EXPECT_NE(late[i], q1[i]) << "joint " << i;
      }
    }
  }
}

TEST(TrajectoryTest, WaypointsRestAtEachWaypoint) {
  const RobotModel& m = Hiro();
  std::vector<Eigen::VectorXd> w(3, Zero());
  w[1][kLeftArm + 1] = -1.0;
  w[1][kLeftArm + 2] = -1.5;
  w[2][kLeftArm + 1] = -0.5;
  w[2][kWaist] = 0.3;
  Result<WaypointTrajectory> r =
      WaypointTrajectory::Plan(w, m.VelocityLimits(), m.AccelerationLimits());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const WaypointTrajectory& t = r.value();
  ASSERT_EQ(t.segments().size(), 2u);
  EXPECT_DOUBLE_EQ(t.duration(), t.segments()[0].duration() + t.segments()[1].duration());
  Eigen::VectorXd vel;
  EXPECT_EQ(t.Position(-1, &vel), w[0]);
  EXPECT_EQ(t.Position(t.segment_start(1), &vel), w[1]);
  EXPECT_EQ(vel.norm(), 0);
  EXPECT_EQ(t.Position(t.duration() + 1, &vel), w[2]);
  EXPECT_EQ(vel.norm(), 0);
  const double mid = t.segment_start(1) + t.segments()[1].duration() / 2;
  EXPECT_EQ(t.Position(mid), t.segments()[1].Position(t.segments()[1].duration() / 2));
  const Status none =
      WaypointTrajectory::Plan({}, m.VelocityLimits(), m.AccelerationLimits()).status();
  EXPECT_EQ(none.code(), Code::kInvalidArgument);
  EXPECT_EQ(none.message(), "trajectory: no waypoints");
  // A bad segment keeps its code, its message prefixed by the segment's number.
  w[2][kLeftArm] = std::nan("");
  const Status nan =
      WaypointTrajectory::Plan(w, m.VelocityLimits(), m.AccelerationLimits()).status();
  EXPECT_EQ(nan.code(), Code::kInvalidArgument);
  EXPECT_EQ(nan.message(), "segment 1: trajectory: joint 3: a position is not finite");
}

}  // namespace
}  // namespace hrc::sim
