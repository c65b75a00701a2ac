// sim/physics/table_cell.h — the bodies of the table cell's furniture and parts, built from
// dimensions the world plugin reads from its config: the work table, the small table's
// tabletop with its four leg sockets, and its legs (README, "The table cell's bodies").
#pragma once

#include <array>
#include <string>

#include "sim/physics/physics_world.h"

namespace hrc::sim {

struct SmallTableGeometry {
  Eigen::Vector3d top_size{0.6, 0.4, 0.03};  // tabletop full extents x, y, z. Default: 0.6 x 0.4
                                             // x 0.03 m
  double top_mass_kg = 2.0;                  // Default: 2
  double leg_radius = 0.02;                  // Default: 0.02 m
  double leg_length = 0.4;                   // Default: 0.4 m
  double leg_mass_kg = 0.3;                  // Default: 0.3
  double socket_inset = 0.05;  // a socket's centre from the tabletop's two nearest edges.
                               // Default: 0.05 m
};

struct WorkTableGeometry {
  Eigen::Vector3d size{1.2, 0.8, 0.72};  // full extents; it stands on z = 0. Default: 1.2 x 0.8
                                         // x 0.72 m
  Eigen::Vector3d centre_xy{0.5, 0, 0};  // where its centre is (z ignored). Default: (0.5, 0)
  double TopZ() const { return size.z(); }
};

// The work table: static box with its top at size.z.
BodySpec WorkTableSpec(const WorkTableGeometry& g, const std::string& name = "work_table");
// The tabletop: a dynamic box at `pose` (its centre).
BodySpec TabletopSpec(const SmallTableGeometry& g, const Pose& pose,
                      const std::string& name = "tabletop");
// A leg: a dynamic cylinder along its local z at `pose` (its centre).
BodySpec LegSpec(const SmallTableGeometry& g, const Pose& pose, const std::string& name);

// Socket i (0..3: (+x,+y), (-x,+y), (-x,-y), (+x,-y)) in the tabletop's frame: on its underside,
// z pointing up into the top.
Pose SocketInTop(const SmallTableGeometry& g, int i);
// Where a leg's centre is, in the tabletop's frame, when it is screwed into socket i: the leg
// hangs below the socket along -z (Attach(leg, tabletop, LegInTop(g, i))).
Pose LegInTop(const SmallTableGeometry& g, int i);

}  // namespace hrc::sim
