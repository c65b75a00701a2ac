// sim/render/example_scene.cc — see example_scene.h.
#include "sim/render/example_scene.h"

#include <cmath>

namespace hrc::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d At(const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  T.translation() = t;
  return T;
}

}  // namespace

Scene ExampleTableCell() {
  Scene s;
  auto& P = s.primitives;
  P.push_back(Primitive::Plane(Isometry3d::Identity(), {0.4f, 0.4f, 0.42f}, 1));
  P.push_back(Primitive::Box(At({0, 0, 0.36}), {0.6, 0.4, 0.36}, {0.55f, 0.45f, 0.3f}, 2));
  P.push_back(Primitive::Box(At({0, 0, 0.735}), {0.3, 0.2, 0.015}, {0.8f, 0.7f, 0.5f}, 3));
  for (int i = 0; i < 4; ++i) {  // leg sockets on the tabletop's corners
    const double x = (i & 1) ? 0.25 : -0.25, y = (i & 2) ? 0.15 : -0.15;
    P.push_back(
        Primitive::Cylinder(At({x, y, 0.755}), 0.025, 0.005, {0.3f, 0.3f, 0.3f}, uint16_t(4 + i)));
  }
  for (int i = 0; i < 4; ++i) {  // legs lying on the work table
    Isometry3d T = At({-0.45 + 0.03 * i, -0.1 + 0.07 * i, 0.74});
    T.rotate(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()));
    P.push_back(Primitive::Cylinder(T, 0.02, 0.2, {0.7f, 0.55f, 0.35f}, uint16_t(8 + i)));
  }
  // Robot arm: a base and five links from the far right corner.
  P.push_back(Primitive::Cylinder(At({0.5, 0.3, 0.77}), 0.08, 0.05, {0.2f, 0.2f, 0.25f}, 12));
  const Vector3d j[6] = {{0.5, 0.3, 0.8},  {0.5, 0.3, 1.1},   {0.35, 0.2, 1.2},
                         {0.2, 0.1, 1.05}, {0.15, 0.05, 0.9}, {0.12, 0.04, 0.82}};
  for (int i = 0; i < 5; ++i) {
    P.push_back(
        Primitive::Capsule(j[i], j[i + 1], 0.06 - 0.008 * i, {0.9f, 0.5f, 0.1f}, uint16_t(13 + i)));
  }
  // A person at the near edge: torso, upper arms, forearms, gloved hands.
  P.push_back(Primitive::Box(At({0, -0.75, 1.1}), {0.2, 0.12, 0.3}, {0.2f, 0.3f, 0.6f}, 20));
  for (int side = 0; side < 2; ++side) {
    const double sx = side ? 1 : -1;
    const Vector3d sh(0.18 * sx, -0.72, 1.3), el(0.25 * sx, -0.55, 1.0), wr(0.12 * sx, -0.25, 0.8),
        fi(0.08 * sx, -0.15, 0.78);
    P.push_back(Primitive::Capsule(sh, el, 0.045, {0.2f, 0.3f, 0.6f}, uint16_t(21 + side)));
    P.push_back(Primitive::Capsule(el, wr, 0.035, {0.85f, 0.7f, 0.6f}, uint16_t(23 + side)));
    P.push_back(Primitive::Capsule(wr, fi, 0.04, {0.1f, 0.7f, 0.2f}, uint16_t(25 + side)));
  }
  P.push_back(Primitive::Sphere({0, -0.72, 1.55}, 0.1, {0.85f, 0.7f, 0.6f}, 27));
  // The gripper's two fingers, a screwdriver and a parts bin on the table.
  P.push_back(Primitive::Box(At({0.10, 0.04, 0.77}), {0.008, 0.015, 0.03}, {0.3f, 0.3f, 0.3f}, 18));
  P.push_back(Primitive::Box(At({0.14, 0.04, 0.77}), {0.008, 0.015, 0.03}, {0.3f, 0.3f, 0.3f}, 19));
  P.push_back(
      Primitive::Capsule({0.35, -0.25, 0.735}, {0.5, -0.2, 0.735}, 0.012, {0.8f, 0.1f, 0.1f}, 28));
  P.push_back(
      Primitive::Box(At({-0.45, 0.28, 0.78}), {0.1, 0.08, 0.06}, {0.2f, 0.4f, 0.8f}, 29));  // head
  return s;
}

}  // namespace hrc::sim
