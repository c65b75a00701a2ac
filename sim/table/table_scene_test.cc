#include "sim/table/table_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

namespace hrc::sim {
namespace {

std::string Urdf() {
  const char* dir = std::getenv("HRC_SOURCE_DIR");
  return std::string(dir ? dir : ".") + "/config/robots/hiro.urdf";
}

std::unique_ptr<TableScene> MakeScene(bool noise) {
  TableSceneConfig cfg;
  cfg.urdf = Urdf();
  cfg.noise = noise;
  auto s = TableScene::Create(cfg);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return nullptr;
  return std::move(*s);
}

// Pixel (u, v) of a cell point, or false when behind the camera.
bool Project(const TableScene& scene, const Eigen::Vector3d& p, double* u, double* v) {
  const Eigen::Vector3d c = scene.CameraPose().inverse() * p;
  if (c.z() <= 0) return false;
  const auto& k = scene.config().camera;
  *u = k.fx * c.x() / c.z() + k.cx;
  *v = k.fy * c.y() / c.z() + k.cy;
  return true;
}

// The camera z at which the ray through pixel (u, v) meets the horizontal plane z = h.
double DepthOnPlane(const TableScene& scene, int u, int v, double h) {
  const auto& k = scene.config().camera;
  const Eigen::Isometry3d T = scene.CameraPose();
  const Eigen::Vector3d dir_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // z = 1
  const Eigen::Vector3d o = T.translation();
  const Eigen::Vector3d d = T.linear() * dir_cam;
  return (h - o.z()) / d.z();  // the ray's parameter is the camera z, since dir_cam.z = 1
}

TEST(TableScene, TheHeadCameraLooksDownAtTheTable) {
  auto scene = MakeScene(false);
  ASSERT_TRUE(scene);
  const Eigen::Vector3d forward = scene->CameraPose().linear().col(2);
  EXPECT_LT(forward.z(), -0.5) << "the optical axis should point down at the table";
  EXPECT_GT(forward.x(), 0.2) << "and forward, towards the person";
  // Pitching the neck further down turns the optical axis down.
  Eigen::VectorXd q = scene->robot_q();
  q[static_cast<Eigen::Index>(kHeadPitch)] += 0.2;
  ASSERT_TRUE(scene->SetRobot(q).ok());
  EXPECT_LT(scene->CameraPose().linear().col(2).z(), forward.z() - 0.05);
}

TEST(TableScene, DepthOfTheBareTableIsItsGeometry) {
  auto scene = MakeScene(false);
  ASSERT_TRUE(scene);
  const RenderOutput& f = scene->RenderFrame(1);
  ASSERT_EQ(f.width, 640);
  const double h = scene->config().work_table.TopZ();
  int checked = 0;
  for (int v = 0; v < f.height; v += 4) {
    for (int u = 0; u < f.width; u += 4) {
      const size_t i = static_cast<size_t>(v) * f.width + u;
      if (f.label[i] != kLabelWorkTable) continue;
      const double z = DepthOnPlane(*scene, u, v, h);
      ASSERT_NEAR(f.depth_m[i], z, 1e-3) << "pixel " << u << "," << v;
      ASSERT_NEAR(f.depth16[i], z * 1000.0, 1.0) << "pixel " << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 2000) << "the camera should see a good part of the table top";
}

TEST(TableScene, NoisyDepthOfTheTableStaysWithinTheNoiseModel) {
  auto exact = MakeScene(false);
  auto noisy = MakeScene(true);
  ASSERT_TRUE(exact && noisy);
  const RenderOutput& e = exact->RenderFrame(7);
  const RenderOutput& n = noisy->RenderFrame(7);
  const NoiseConfig& nc = noisy->config().noise_config;
  int checked = 0, outside = 0, missing = 0;
  double sum_err = 0;
  for (size_t i = 0; i < e.label.size(); i += 7) {
    if (e.label[i] != kLabelWorkTable) continue;
    const double z = e.depth_m[i];
    if (n.depth16[i] == 0) {
      ++missing;
      continue;
    }
    const double sigma = nc.axial_sigma_per_m2 * z * z;
    const double step = z * z / (nc.disparity_focal_px * nc.baseline_m * nc.disparity_subpixel);
    const double err = n.depth16[i] / 1000.0 - z;
    sum_err += err;
    outside += std::abs(err) > 5 * sigma + step + 1e-3;
    ++checked;
  }
  ASSERT_GT(checked, 2000);
  EXPECT_LT(outside, checked / 200) << "more than 0.5 % of the pixels beyond 5 sigma + a step";
  EXPECT_LT(std::abs(sum_err / checked), 1.5e-3) << "noise should not bias the depth";
  EXPECT_LT(missing, checked / 10) << "a frontal table top should keep most of its depth";
}

TEST(TableScene, TheGloveColourIsWhereTheHandIs) {
  auto scene = MakeScene(false);
  ASSERT_TRUE(scene);
  const RenderOutput& f = scene->RenderFrame(1);
  for (Side side : {Side::kLeft, Side::kRight}) {
    const ArmPose& arm = scene->arm(side);
    double u, v;
    ASSERT_TRUE(Project(*scene, (arm.wrist + arm.tip) / 2, &u, &v));
    ASSERT_GE(u, 0);
    ASSERT_LT(u, f.width);
    ASSERT_GE(v, 0);
    ASSERT_LT(v, f.height);
    const size_t i = static_cast<size_t>(std::lround(v)) * f.width + std::lround(u);
    const uint16_t hand_label = kLabelPerson0 + (side == Side::kLeft ? 3 : 6);
    EXPECT_EQ(f.label[i], hand_label);
    const int r = f.rgb8[3 * i], g = f.rgb8[3 * i + 1], b = f.rgb8[3 * i + 2];
    EXPECT_GT(g, r + 30) << "a green glove";
    EXPECT_GT(g, b + 30);
  }
  // And nothing else in the picture has the glove's colour.
  int green = 0, green_on_hands = 0;
  for (size_t i = 0; i < f.label.size(); ++i) {
    const int r = f.rgb8[3 * i], g = f.rgb8[3 * i + 1], b = f.rgb8[3 * i + 2];
    if (g > r + 30 && g > b + 30) {
      ++green;
      green_on_hands += f.label[i] == kLabelPerson0 + 3 || f.label[i] == kLabelPerson0 + 6;
    }
  }
  EXPECT_GT(green, 100);
  EXPECT_EQ(green_on_hands, green);
}

TEST(TableScene, APartThePersonCarriesMovesWithTheHand) {
  auto scene = MakeScene(false);
  ASSERT_TRUE(scene);
  PhysicsWorld& w = scene->physics();
  const BodyId leg = scene->leg(1);
  const BodyId hand = scene->hand(Side::kRight);
  w.Step(24);  // let the legs settle on the table
  ASSERT_TRUE(w.AttachAsIs(leg, hand).ok());
  const Eigen::Isometry3d rel0 = w.PoseOf(hand).inverse() * w.PoseOf(leg);
  const Eigen::Vector3d leg0 = w.PoseOf(leg).translation();
  // The hand lifts and moves towards the tabletop over half a second.
  const ArmPose start = scene->arm(Side::kRight);
  for (int k = 1; k <= 120; ++k) {
    const Eigen::Vector3d target =
        MinJerk(start.wrist, start.wrist + Eigen::Vector3d(-0.12, -0.05, 0.10), k / 120.0);
    ASSERT_TRUE(scene
                    ->SetPerson(scene->arm(Side::kLeft),
                                SolveArm(scene->config().person, Side::kRight, target))
                    .ok());
    w.Step(1);
  }
  const Eigen::Isometry3d rel1 = w.PoseOf(hand).inverse() * w.PoseOf(leg);
  EXPECT_LT((rel1.translation() - rel0.translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(rel1.linear() * rel0.linear().transpose()).angle(), 1e-3);
  const Eigen::Vector3d leg1 = w.PoseOf(leg).translation();
  EXPECT_GT((leg1 - leg0).norm(), 0.10) << "the leg should have been carried";
  // The camera sees it where it now is: its pixels' centroid is near its projected centre.
  const RenderOutput& f = scene->RenderFrame(1);
  double su = 0, sv = 0;
  int n = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      if (f.label[static_cast<size_t>(v) * f.width + u] == kLabelLeg0 + 1) {
        su += u;
        sv += v;
        ++n;
      }
    }
  }
  ASSERT_GT(n, 50);
  double u, v;
  ASSERT_TRUE(Project(*scene, leg1, &u, &v));
  EXPECT_NEAR(su / n, u, 20);
  EXPECT_NEAR(sv / n, v, 20);
}

TEST(TableScene, TheSameStepsGiveTheSameFrameAndState) {
  auto a = MakeScene(true);
  auto b = MakeScene(true);
  ASSERT_TRUE(a && b);
  for (TableScene* s : {a.get(), b.get()}) {
    Eigen::VectorXd q = s->robot_q();
    q[static_cast<Eigen::Index>(kLeftArm + 1)] = -0.4;
    ASSERT_TRUE(s->SetRobot(q).ok());
    s->physics().Step(48);
  }
  EXPECT_EQ(a->physics().StateHash(), b->physics().StateHash());
  const RenderOutput& fa = a->RenderFrame(11);
  const std::vector<uint8_t> rgb = fa.rgb8;
  const std::vector<uint16_t> depth = fa.depth16;
  const RenderOutput& fb = b->RenderFrame(11);
  EXPECT_EQ(rgb, fb.rgb8);
  EXPECT_EQ(depth, fb.depth16);
  const RenderOutput& fc = b->RenderFrame(12);  // another frame's noise
  EXPECT_NE(depth, fc.depth16);
}

TEST(TableScene, AWrongJointVectorIsRefused) {
  auto scene = MakeScene(false);
  ASSERT_TRUE(scene);
  Status s = scene->SetRobot(Eigen::VectorXd::Zero(3));
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find("17"), std::string::npos) << s.message();
  TableSceneConfig cfg;
  cfg.urdf = "/nonexistent/hiro.urdf";
  auto bad = TableScene::Create(cfg);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("/nonexistent/hiro.urdf"), std::string::npos)
      << bad.status().message();
}

}  // namespace
}  // namespace hrc::sim
