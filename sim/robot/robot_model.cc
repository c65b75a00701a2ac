// sim/robot/robot_model.cc — loading the URDF (a check of our own over the XML, then
// liburdfdom for the tree), the joint order, forward kinematics and capsules.
//
// The check comes first because liburdfdom reports its errors only on its console and
// defaults a missing lower/upper limit to 0 without a word: ours names the file, the line
// and the element, and refuses what the kinematics needs and is not there.
#include "sim/robot/robot_model.h"

#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

namespace hrc::sim {
namespace {

std::string Where(const std::string& source, const TiXmlElement* e) {
  return source + " line " + std::to_string(e->Row());
}

// Returns "" or the first problem of the XML, naming the file, line and element.
std::string CheckXml(const std::string& xml, const std::string& source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    return source + " line " + std::to_string(doc.ErrorRow()) + ": not XML: " + doc.ErrorDesc();
  }
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    return source + ": the root element is not <robot>";
  }
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const char* type = j->Attribute("type");
    if (name == nullptr) return Where(source, j) + ": <joint> without a name";
    const std::string at = Where(source, j) + ": joint '" + name + "'";
    if (type == nullptr) return at + " has no type";
    const std::string t = type;
    if (t == "fixed") continue;
    if (t != "revolute" && t != "prismatic") {
      return at + ": type '" + t + "' is not supported (revolute, prismatic or fixed)";
    }
    const TiXmlElement* axis = j->FirstChildElement("axis");
    if (axis == nullptr || axis->Attribute("xyz") == nullptr) {
      return at + " has no <axis xyz=...>";
    }
    const TiXmlElement* limit = j->FirstChildElement("limit");
    if (limit == nullptr) return at + " has no <limit>";
    double lower = 0, upper = 0, velocity = 0;
    for (const char* attr : {"lower", "upper", "velocity", "effort"}) {
      double v = 0;
      const int r = limit->QueryDoubleAttribute(attr, &v);
      if (r == TIXML_NO_ATTRIBUTE) return at + ": <limit> lacks '" + attr + "'";
      if (r != TIXML_SUCCESS || !std::isfinite(v)) {
        return at + ": <limit " + attr + "> is not a number";
      }
      if (std::string(attr) == "lower") lower = v;
      if (std::string(attr) == "upper") upper = v;
      if (std::string(attr) == "velocity") velocity = v;
    }
    if (!(lower <= upper)) return at + ": <limit> lower > upper";
    if (!(velocity > 0)) return at + ": <limit velocity> must be > 0";
  }
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr;
       l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    if (name == nullptr) return Where(source, l) + ": <link> without a name";
    for (const TiXmlElement* c = l->FirstChildElement("collision"); c != nullptr;
         c = c->NextSiblingElement("collision")) {
      const TiXmlElement* g = c->FirstChildElement("geometry");
      const bool shape = g != nullptr && (g->FirstChildElement("cylinder") != nullptr ||
                                          g->FirstChildElement("sphere") != nullptr);
      if (!shape) {
        return Where(source, c) + ": link '" + name +
               "': a <collision> must be a <cylinder> (read as a capsule) or a <sphere>";
      }
    }
  }
  return "";
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

double AccelerationFor(const std::string& name, const AccelerationDefaults& a) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  if (starts("CHEST_")) return a.waist;
  if (starts("HEAD_")) return a.head;
  if (starts("LHAND_") || starts("RHAND_")) return a.gripper;
  return a.arm;
}

}  // namespace

Result<RobotModel> RobotModel::Load(const std::string& path,
                                    const AccelerationDefaults& acceleration) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound(path + ": cannot open the URDF");
  std::ostringstream text;
  text << in.rdbuf();
  return Parse(text.str(), path, acceleration);
}

Result<RobotModel> RobotModel::Parse(const std::string& xml, const std::string& source,
                                     const AccelerationDefaults& acceleration) {
  // Every error below is the file's (or the caller's acceleration limits'): invalid_argument.
  if (std::string problem = CheckXml(xml, source); !problem.empty()) {
    return InvalidArgument(problem);
  }
  for (double a : {acceleration.waist, acceleration.head, acceleration.arm, acceleration.gripper}) {
    if (!(a > 0) || !std::isfinite(a)) {
      return InvalidArgument(source + ": acceleration limits must be finite and > 0");
    }
  }

  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    return InvalidArgument(source + ": liburdfdom: " + e.what());
  }
  if (!urdf || !urdf->getRoot()) {
    return InvalidArgument(source + ": liburdfdom rejected the robot (its reason is on stderr)");
  }

  RobotModel m;
  m.source_ = source;
  std::map<std::string, std::string> mimic_of;  // joint -> the joint it mimics
  // Depth first from the root, a link's child joints in name order: parents before children.
  std::function<std::string(const urdf::LinkConstSharedPtr&, int)> visit =
      [&](const urdf::LinkConstSharedPtr& ul, int parent_joint) -> std::string {
    Link link;
    link.name = ul->name;
    link.parent_joint = parent_joint;
    if (ul->inertial) link.mass = ul->inertial->mass;
    for (const urdf::CollisionSharedPtr& c : ul->collision_array) {
      const Eigen::Isometry3d t = ToIsometry(c->origin);
      Capsule cap;
      if (c->geometry && c->geometry->type == urdf::Geometry::CYLINDER) {
        const auto& cyl = static_cast<const urdf::Cylinder&>(*c->geometry);
        cap.a = t * Eigen::Vector3d(0, 0, -cyl.length / 2);
        cap.b = t * Eigen::Vector3d(0, 0, cyl.length / 2);
        cap.radius = cyl.radius;
      } else if (c->geometry && c->geometry->type == urdf::Geometry::SPHERE) {
        cap.a = cap.b = t.translation();
        cap.radius = static_cast<const urdf::Sphere&>(*c->geometry).radius;
      } else {
        return source + ": link '" + ul->name + "': a collision that is not a cylinder or sphere";
      }
      if (!(cap.radius > 0)) return source + ": link '" + ul->name + "': capsule radius <= 0";
      link.capsules.push_back(cap);
    }
    const int link_index = static_cast<int>(m.links_.size());
    m.links_.push_back(std::move(link));

    std::vector<urdf::JointSharedPtr> children = ul->child_joints;
    std::sort(children.begin(), children.end(),
              [](const auto& a, const auto& b) { return a->name < b->name; });
    for (const urdf::JointSharedPtr& uj : children) {
      Joint j;
      j.name = uj->name;
      j.parent_link = link_index;
      j.origin = ToIsometry(uj->parent_to_joint_origin_transform);
      switch (uj->type) {
        case urdf::Joint::FIXED:
          j.type = JointType::kFixed;
          break;
        case urdf::Joint::REVOLUTE:
          j.type = JointType::kRevolute;
          break;
        case urdf::Joint::PRISMATIC:
          j.type = JointType::kPrismatic;
          break;
        default:
          return source + ": joint '" + uj->name + "': unsupported type";
      }
      if (j.type != JointType::kFixed) {
        Eigen::Vector3d axis(uj->axis.x, uj->axis.y, uj->axis.z);
        if (!(axis.norm() > 1e-9)) return source + ": joint '" + uj->name + "': zero <axis>";
        j.axis = axis.normalized();
        if (!uj->limits) return source + ": joint '" + uj->name + "' has no <limit>";
        j.limits.lower = uj->limits->lower;
        j.limits.upper = uj->limits->upper;
        j.limits.velocity = uj->limits->velocity;
        j.limits.effort = uj->limits->effort;
        j.limits.acceleration = AccelerationFor(uj->name, acceleration);
        if (uj->mimic) {
          mimic_of[uj->name] = uj->mimic->joint_name;
          j.mimic_multiplier = uj->mimic->multiplier;
          j.mimic_offset = uj->mimic->offset;
        }
      }
      const int joint_index = static_cast<int>(m.joints_.size());
      m.joints_.push_back(std::move(j));
      const urdf::LinkConstSharedPtr child = urdf->getLink(uj->child_link_name);
      if (!child) {
        return source + ": joint '" + uj->name + "': no link '" + uj->child_link_name + "'";
      }
      m.joints_[joint_index].child_link = static_cast<int>(m.links_.size());
      if (std::string e = visit(child, joint_index); !e.empty()) return e;
    }
    return "";
  };
  if (std::string e = visit(urdf->getRoot(), -1); !e.empty()) return InvalidArgument(e);
  if (m.links_.front().name != kBaseFrame) {
    return InvalidArgument(source + ": the root link is '" + m.links_.front().name + "', not " +
                           kBaseFrame);
  }

  for (const char* name : kJointOrder) {
    const std::optional<int> j = m.JointIndex(name);
    if (!j || m.joints_[*j].type == JointType::kFixed || mimic_of.count(name) != 0) {
      return InvalidArgument(
          source + ": joint '" + name +
          "' is missing or not an actuated joint (sim/robot/README.md, joint order)");
    }
    m.joints_[*j].index = static_cast<int>(m.actuated_.size());
    m.actuated_.push_back(*j);
  }
  for (Joint& j : m.joints_) {
    if (j.type == JointType::kFixed || j.index >= 0) continue;
    const auto it = mimic_of.find(j.name);
    if (it == mimic_of.end()) {
      return InvalidArgument(source + ": joint '" + j.name +
                             "' is actuated but not in sim/robot's joint order");
    }
    const std::optional<int> target = m.JointIndex(it->second);
    if (!target || m.joints_[*target].index < 0) {
      return InvalidArgument(source + ": joint '" + j.name + "' mimics '" + it->second +
                             "', which is not an actuated joint");
    }
    j.mimic = m.joints_[*target].index;
  }
  return m;
}

std::optional<int> RobotModel::LinkIndex(std::string_view name) const {
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> RobotModel::JointIndex(std::string_view name) const {
  for (size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

Eigen::VectorXd RobotModel::LowerLimits() const {
  Eigen::VectorXd v(dof());
  for (size_t i = 0; i < dof(); ++i) v[i] = actuated(i).limits.lower;
  return v;
}
Eigen::VectorXd RobotModel::UpperLimits() const {
  Eigen::VectorXd v(dof());
  for (size_t i = 0; i < dof(); ++i) v[i] = actuated(i).limits.upper;
  return v;
}
Eigen::VectorXd RobotModel::VelocityLimits() const {
  Eigen::VectorXd v(dof());
  for (size_t i = 0; i < dof(); ++i) v[i] = actuated(i).limits.velocity;
  return v;
}
Eigen::VectorXd RobotModel::AccelerationLimits() const {
  Eigen::VectorXd v(dof());
  for (size_t i = 0; i < dof(); ++i) v[i] = actuated(i).limits.acceleration;
  return v;
}

Eigen::VectorXd RobotModel::Clamp(const Eigen::VectorXd& q) const {
  Eigen::VectorXd c = q;
  for (size_t i = 0; i < dof(); ++i) {
    c[i] = std::clamp(q[i], actuated(i).limits.lower, actuated(i).limits.upper);
  }
  return c;
}

double RobotModel::JointValue(const Eigen::VectorXd& q, int j) const {
  const Joint& joint = joints_[j];
  if (joint.type == JointType::kFixed) return 0;
  if (joint.index >= 0) return q[joint.index];
  return joint.mimic_multiplier * q[joint.mimic] + joint.mimic_offset;
}

std::vector<Eigen::Isometry3d> RobotModel::LinkPoses(const Eigen::VectorXd& q) const {
  std::vector<Eigen::Isometry3d> poses(links_.size(), base_pose_);
  for (size_t j = 0; j < joints_.size(); ++j) {
    const Joint& joint = joints_[j];
    Eigen::Isometry3d t = poses[joint.parent_link] * joint.origin;
    const double v = JointValue(q, static_cast<int>(j));
    if (joint.type == JointType::kRevolute) {
      t.rotate(Eigen::AngleAxisd(v, joint.axis));
    } else if (joint.type == JointType::kPrismatic) {
      t.translate(v * joint.axis);
    }
    poses[joint.child_link] = t;
  }
  return poses;
}

std::optional<Eigen::Isometry3d> RobotModel::FramePose(const Eigen::VectorXd& q,
                                                       std::string_view frame) const {
  const std::optional<int> link = LinkIndex(frame);
  if (!link) return std::nullopt;
  return LinkPoses(q)[*link];
}

std::vector<PlacedCapsule> RobotModel::Capsules(const Eigen::VectorXd& q) const {
  const std::vector<Eigen::Isometry3d> poses = LinkPoses(q);
  std::vector<PlacedCapsule> out;
  for (size_t l = 0; l < links_.size(); ++l) {
    for (const Capsule& c : links_[l].capsules) {
      out.push_back({static_cast<int>(l), {poses[l] * c.a, poses[l] * c.b, c.radius}});
    }
  }
  return out;
}

std::vector<int> RobotModel::ChainTo(int link) const {
  std::vector<int> chain;
  for (int j = links_[link].parent_joint; j >= 0; j = links_[joints_[j].parent_link].parent_joint) {
    if (joints_[j].index >= 0) chain.push_back(joints_[j].index);
  }
  std::reverse(chain.begin(), chain.end());
  return chain;
}

}  // namespace hrc::sim
