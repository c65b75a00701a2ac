// sim/table/table_scene.cc — see table_scene.h.
#include "sim/table/table_scene.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace hrc::sim {
namespace {

// The neck's pitch at the start: the camera looks down at the work table.
constexpr double kStartNeckPitch = 0.85;  // rad
// Bullet refuses a capsule of no length: a sphere-like capsule gets this half length.
constexpr double kMinHalfLength = 1e-4;

Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

}  // namespace

Eigen::Isometry3d CapsulePose(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = (a + b) / 2;
  const Eigen::Vector3d d = b - a;
  if (d.norm() > 1e-12) {
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d.normalized())
                        .toRotationMatrix();
  }
  return pose;
}

TableScene::TableScene(const TableSceneConfig& config) : config_(config) {}
TableScene::~TableScene() = default;

Result<std::unique_ptr<TableScene>> TableScene::Create(const TableSceneConfig& config) {
  std::unique_ptr<TableScene> scene(new TableScene(config));
  Status s = scene->Build();
  if (!s.ok()) return s;
  return scene;
}

Status TableScene::Build() {
  auto robot = RobotModel::Load(config_.urdf);
  if (!robot.ok()) return robot.status().Prefixed("table scene: robot");
  robot_ = std::make_unique<RobotModel>(std::move(*robot));
  robot_->set_base_pose(config_.robot_base);
  HRC_RETURN_IF_ERROR(
      PhysicsWorld::ValidateConfig(config_.physics).Prefixed("table scene: physics"));
  physics_ = std::make_unique<PhysicsWorld>(config_.physics);

  const WorkTableGeometry& wt = config_.work_table;
  const SmallTableGeometry& st = config_.small_table;
  const double top_z = wt.TopZ();
  auto add = [this](const BodySpec& spec, BodyId* id) -> Status {
    auto r = physics_->AddBody(spec);
    if (!r.ok()) return r.status().Prefixed("table scene: body '" + spec.name + "'");
    *id = *r;
    return Status();
  };
  HRC_RETURN_IF_ERROR(add(WorkTableSpec(wt), &work_table_));
  // The tabletop lies on the work table between the robot and the person, 0.10 m nearer
  // the robot than the table's middle.
  const double cx = wt.centre_xy.x();
  const double top_x = cx - 0.10;
  HRC_RETURN_IF_ERROR(add(TabletopSpec(st, At(top_x, 0, top_z + st.top_size.z() / 2)), &tabletop_));
  // The legs lie on their sides along y, in two staggered rows between the tabletop and
  // the person.
  const double leg_x = top_x + st.top_size.x() / 2 + 0.08;
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d pose = At(leg_x + 0.05 * (i % 2), -0.36 + 0.24 * i, top_z + st.leg_radius);
    pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    HRC_RETURN_IF_ERROR(
        add(LegSpec(st, pose, "leg" + std::to_string(i)), &legs_[static_cast<size_t>(i)]));
  }

  // The robot's capsules at q = 0 with the neck pitched down.
  q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot_->dof()));
  q_[static_cast<Eigen::Index>(kHeadPitch)] = kStartNeckPitch;
  const auto caps = robot_->Capsules(q_);
  // A kinematic capsule body, moved by SetRobot / SetPerson.
  auto add_capsule = [&](const std::string& name, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b, double radius, std::vector<BodyId>* out) {
    BodySpec spec;
    spec.name = name;
    spec.shape = Shape::Capsule(radius, std::max((b - a).norm() / 2, kMinHalfLength));
    spec.kinematic = true;
    spec.pose = CapsulePose(a, b);
    BodyId id{};
    HRC_RETURN_IF_ERROR(add(spec, &id));
    out->push_back(id);
    return Status();
  };
  for (size_t i = 0; i < caps.size(); ++i) {
    const Capsule& c = caps[i].capsule;
    const std::string& link = robot_->links()[static_cast<size_t>(caps[i].link)].name;
    HRC_RETURN_IF_ERROR(
        add_capsule("robot/" + std::to_string(i) + "/" + link, c.a, c.b, c.radius, &robot_bodies_));
    robot_body_link_.push_back(caps[i].link);
  }

  // The person, hands resting over the table's near edge.
  const PersonBody& body = config_.person;
  const double edge_x = cx + wt.size.x() / 2;
  left_ = SolveArm(body, Side::kLeft, Eigen::Vector3d(edge_x - 0.1, -0.15, top_z + 0.12));
  right_ = SolveArm(body, Side::kRight, Eigen::Vector3d(edge_x - 0.1, 0.15, top_z + 0.12));
  for (const BodyCapsule& c : BodyCapsules(body, left_, right_)) {
    HRC_RETURN_IF_ERROR(add_capsule("person/" + c.name, c.a, c.b, c.radius, &person_bodies_));
  }
  return Status();
}

BodyId TableScene::hand(Side side) const {
  // BodyCapsules' order: torso, left upper arm, forearm, hand, right upper arm, forearm, hand.
  return person_bodies_[side == Side::kLeft ? 3 : 6];
}

std::optional<BodyId> TableScene::RobotLinkBody(const std::string& link) const {
  const auto index = robot_->LinkIndex(link);
  if (!index) return std::nullopt;
  for (size_t i = 0; i < robot_bodies_.size(); ++i) {
    if (robot_body_link_[i] == *index) return robot_bodies_[i];
  }
  return std::nullopt;
}

Status TableScene::SetRobot(const Eigen::VectorXd& q) {
  if (q.size() != static_cast<Eigen::Index>(robot_->dof())) {
    return InvalidArgument("table scene: a joint vector of " + std::to_string(q.size()) +
                           " values, the robot has " + std::to_string(robot_->dof()));
  }
  q_ = robot_->Clamp(q);
  const auto caps = robot_->Capsules(q_);
  for (size_t i = 0; i < caps.size() && i < robot_bodies_.size(); ++i) {
    HRC_RETURN_IF_ERROR(physics_->SetKinematicPose(
        robot_bodies_[i], CapsulePose(caps[i].capsule.a, caps[i].capsule.b)));
  }
  return Status();
}

Status TableScene::SetPerson(const ArmPose& left, const ArmPose& right) {
  left_ = left;
  right_ = right;
  const auto caps = BodyCapsules(config_.person, left_, right_);
  for (size_t i = 0; i < caps.size() && i < person_bodies_.size(); ++i) {
    HRC_RETURN_IF_ERROR(
        physics_->SetKinematicPose(person_bodies_[i], CapsulePose(caps[i].a, caps[i].b)));
  }
  return Status();
}

Eigen::Isometry3d TableScene::CameraPose() const { return *robot_->FramePose(q_, kCameraFrame); }

const Scene& TableScene::BuildScene() {
  scene_.primitives.clear();
  auto albedo_of = [](const std::array<uint8_t, 3>& rgb) {
    return std::array<float, 3>{rgb[0] / 255.0f, rgb[1] / 255.0f, rgb[2] / 255.0f};
  };
  const auto& wt = physics_->Spec(work_table_);
  scene_.primitives.push_back(Primitive::Box(physics_->PoseOf(work_table_), wt.shape.half_extents,
                                             config_.work_table_albedo, kLabelWorkTable));
  const auto& top = physics_->Spec(tabletop_);
  scene_.primitives.push_back(Primitive::Box(physics_->PoseOf(tabletop_), top.shape.half_extents,
                                             config_.tabletop_albedo, kLabelTabletop));
  for (int i = 0; i < 4; ++i) {
    const BodySpec& leg = physics_->Spec(legs_[static_cast<size_t>(i)]);
    scene_.primitives.push_back(Primitive::Cylinder(
        physics_->PoseOf(legs_[static_cast<size_t>(i)]), leg.shape.radius, leg.shape.half_length,
        config_.leg_albedo, static_cast<uint16_t>(kLabelLeg0 + i)));
  }
  const auto caps = robot_->Capsules(q_);
  for (size_t i = 0; i < caps.size(); ++i) {
    scene_.primitives.push_back(Primitive::Capsule(caps[i].capsule.a, caps[i].capsule.b,
                                                   caps[i].capsule.radius, config_.robot_albedo,
                                                   static_cast<uint16_t>(kLabelRobot0 + i)));
  }
  const auto person = BodyCapsules(config_.person, left_, right_);
  for (size_t i = 0; i < person.size(); ++i) {
    scene_.primitives.push_back(Primitive::Capsule(person[i].a, person[i].b, person[i].radius,
                                                   albedo_of(person[i].rgb),
                                                   static_cast<uint16_t>(kLabelPerson0 + i)));
  }
  return scene_;
}

const RenderOutput& TableScene::RenderFrame(uint64_t frame_seed) {
  Render(BuildScene(), config_.camera, CameraPose(), frame_);
  if (config_.noise) ApplyKinectNoise(frame_, config_.camera, frame_seed, config_.noise_config);
  return frame_;
}

}  // namespace hrc::sim
