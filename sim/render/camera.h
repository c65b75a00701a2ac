// sim/render/camera.h — a pinhole camera with the OpenCV optical convention (z forward,
// x right, y down; pixel (u, v) is the ray through x = (u - cx) / fx, y = (v - cy) / fy,
// z = 1), with the Microsoft Kinect v1's defaults. See sim/render/README.md.
#pragma once

#include <Eigen/Geometry>

namespace hrc::sim {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 525.0, fy = 525.0;
  double cx = 319.5, cy = 239.5;

  // Kinect v1 colour/registered depth at 640x480 (the defaults above).
  static CameraIntrinsics KinectVga() { return {}; }
  // The same camera at 320x240: focal lengths halved, centre at the halved image's centre.
  static CameraIntrinsics KinectQvga() { return {320, 240, 262.5, 262.5, 159.5, 119.5}; }
};

// T_cell_camera for a camera at `eye` looking at `target`, image "up" as close to `up` as
// possible (`up` must not be parallel to target - eye). The camera frame is OpenCV's.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up);

}  // namespace hrc::sim
