// sim/physics/table_cell.cc — the table cell's bodies from their dimensions (table_cell.h).
#include "sim/physics/table_cell.h"

#include <cstdlib>

namespace hrc::sim {

BodySpec WorkTableSpec(const WorkTableGeometry& g, const std::string& name) {
  BodySpec s;
  s.name = name;
  s.shape = Shape::Box(g.size / 2);
  s.mass_kg = 0;
  s.friction = 0.6;
  s.pose = Pose::Identity();
  s.pose.translation() = Eigen::Vector3d(g.centre_xy.x(), g.centre_xy.y(), g.size.z() / 2);
  return s;
}

BodySpec TabletopSpec(const SmallTableGeometry& g, const Pose& pose, const std::string& name) {
  BodySpec s;
  s.name = name;
  s.shape = Shape::Box(g.top_size / 2);
  s.mass_kg = g.top_mass_kg;
  s.friction = 0.6;
  s.pose = pose;
  return s;
}

BodySpec LegSpec(const SmallTableGeometry& g, const Pose& pose, const std::string& name) {
  BodySpec s;
  s.name = name;
  s.shape = Shape::Cylinder(g.leg_radius, g.leg_length / 2);
  s.mass_kg = g.leg_mass_kg;
  s.friction = 0.6;
  s.rolling_friction = 0.001;  // a leg lying on its side rolls to a stop, as wood does
  s.pose = pose;
  return s;
}

Pose SocketInTop(const SmallTableGeometry& g, int i) {
  if (i < 0 || i > 3) std::abort();  // a developer's mistake: there are four sockets
  static constexpr double kSx[4] = {1, -1, -1, 1};
  static constexpr double kSy[4] = {1, 1, -1, -1};
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(kSx[i] * (g.top_size.x() / 2 - g.socket_inset),
                                    kSy[i] * (g.top_size.y() / 2 - g.socket_inset),
                                    -g.top_size.z() / 2);
  return p;
}

Pose LegInTop(const SmallTableGeometry& g, int i) {
  Pose p = SocketInTop(g, i);
  p.translation().z() -= g.leg_length / 2;
  return p;
}

}  // namespace hrc::sim
