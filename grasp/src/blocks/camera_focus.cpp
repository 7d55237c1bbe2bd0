#include "vsgrasp/grasp/blocks/camera_focus.h"

#include <cmath>

namespace vsgrasp {

CameraFocus::CameraFocus(const PanTiltGeometry& model, const CameraFocusParams& p)
    : model_(model), enabled_(p.enabled), deadband_rad_(p.deadband_rad) {}

std::optional<Eigen::Vector2d> CameraFocus::step(const Eigen::Vector3d& look_at,
                                                 const Eigen::Isometry3d& T_base_camera) const {
  if (!enabled_) return std::nullopt;
  const Eigen::Vector3d in_cam = T_base_camera.inverse() * look_at;
  if (!(std::atan2(std::hypot(in_cam.x(), in_cam.y()), in_cam.z()) > deadband_rad_)) return std::nullopt;
  return panTiltLookingAt(model_, look_at);
}

}  // namespace vsgrasp
