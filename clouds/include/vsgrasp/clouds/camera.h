#pragma once
// Pinhole camera model with optional distortion coefficients (ROS camera_info
// conventions: plumb_bob = k1 k2 p1 p2 k3). Pixel (u, v) has its centre at
// integer coordinates; u grows to the right, v downwards; the optical frame
// has x right, y down, z forward (REP 103 "_optical" frame).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace vsgrasp {

struct PinholeIntrinsics {
  int width = 0;              // px
  int height = 0;             // px
  double fx = 0.0, fy = 0.0;  // focal lengths, px
  double cx = 0.0, cy = 0.0;  // principal point, px
  std::string distortion_model = "plumb_bob";
  std::vector<double> distortion;  // empty or all zero: undistorted

  bool valid() const { return width > 0 && height > 0 && fx > 0.0 && fy > 0.0; }

  // Point in the optical frame (metres) -> pixel coordinates. Ignores distortion:
  // depth images from RGB-D sensors are already rectified.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const { return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy}; }
  // Pixel + depth along the optical axis (metres) -> point in the optical frame.
  Eigen::Vector3d backproject(double u, double v, double z) const { return {(u - cx) * z / fx, (v - cy) * z / fy, z}; }
  bool contains(double u, double v) const { return u >= -0.5 && v >= -0.5 && u < width - 0.5 && v < height - 0.5; }
};

// The Kinect / Xtion VGA defaults used by TUM RGB-D ("ROS default") and by
// the generated test frames: 640x480, fx = fy = 525, centre (319.5, 239.5).
PinholeIntrinsics kinectDefaultIntrinsics();

// Throws vsgrasp::Error naming `what` (a file or device) when the intrinsics are unusable.
void validateIntrinsics(const PinholeIntrinsics& k, const std::string& what);

}  // namespace vsgrasp
