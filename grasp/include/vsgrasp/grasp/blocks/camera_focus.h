#pragma once
// CameraFocus: keep a point (the estimated gripper) near the middle of the image.
//   in:    the point to look at (base frame), the frame's camera pose
//   out:   the pan and tilt to command, or none (focusing off, or the point within
//          deadband_rad of the optical axis)
//   state: none (the pan-tilt model, injected error included, is a parameter)
#include <Eigen/Geometry>
#include <optional>

#include "vsgrasp/drivers/camera_mount.h"

namespace vsgrasp {

struct CameraFocusParams {  // grasp.yaml camera.*
  bool enabled = false;     // camera.focus
  double deadband_rad = 0;  // camera.deadband_rad
};

class CameraFocus {
 public:
  CameraFocus(const PanTiltGeometry& model, const CameraFocusParams& p);
  std::optional<Eigen::Vector2d> step(const Eigen::Vector3d& look_at, const Eigen::Isometry3d& T_base_camera) const;

 private:
  PanTiltGeometry model_;
  bool enabled_;
  double deadband_rad_;
};

}  // namespace vsgrasp
