#include "vsgrasp/drivers/camera_mount.h"

#include <algorithm>
#include <cmath>

namespace vsgrasp {

Eigen::Isometry3d cameraPoseInBase(const PanTiltGeometry& g, double pan, double tilt) {
  Eigen::Matrix3d optical;  // columns: optical x, y, z in the tilt frame at rest
  optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(g.pan_axis_in_base);
  T.rotate(g.mount_rotation);
  T.rotate(Eigen::AngleAxisd(pan, Eigen::Vector3d::UnitZ()));
  T.translate(Eigen::Vector3d(0, 0, g.tilt_height_m));
  T.rotate(Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()));
  T.translate(g.camera_in_tilt);
  T.rotate(optical);
  return T;
}

Eigen::Vector2d panTiltLookingAt(const PanTiltGeometry& g, const Eigen::Vector3d& p) {
  // Pan first (the camera offset across the axis is zero in y), then solve the
  // tilt in the pan plane, where the camera sits at camera_in_tilt from the tilt axis.
  const Eigen::Vector3d a =
      g.mount_rotation.transpose() * (p - g.pan_axis_in_base) - Eigen::Vector3d(0, 0, g.tilt_height_m);
  const double pan = std::atan2(a.y(), a.x());
  const double horiz = std::hypot(a.x(), a.y()), down = -a.z();
  // Optical axis through the tilt plane: the ray from the tilt axis at angle
  // tilt, offset by camera_in_tilt; iterate twice (the offset is a few cm).
  double tilt = std::atan2(down, horiz);
  for (int i = 0; i < 3; ++i) {
    const double c = std::cos(tilt), s = std::sin(tilt);
    const double cx = g.camera_in_tilt.x() * c + g.camera_in_tilt.z() * s;  // camera position in the pan plane
    const double cz = -g.camera_in_tilt.x() * s + g.camera_in_tilt.z() * c;
    tilt = std::atan2(down + cz, horiz - cx);
  }
  return {std::clamp(pan, g.pan_min_rad, g.pan_max_rad), std::clamp(tilt, g.tilt_min_rad, g.tilt_max_rad)};
}

PanTiltGeometry withModelError(PanTiltGeometry g, const Eigen::Vector3d& e, const Eigen::Vector3d& turn_rad) {
  g.pan_axis_in_base += e;
  if (turn_rad.norm() > 0)
    g.mount_rotation = Eigen::AngleAxisd(turn_rad.norm(), turn_rad.normalized()) * g.mount_rotation;
  return g;
}

Eigen::Isometry3d mountPose(const PanTiltGeometry& g) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = g.mount_rotation;
  T.translation() = g.pan_axis_in_base;
  return T;
}

PanTiltGeometry correctedMount(PanTiltGeometry g, const Eigen::Isometry3d& C) {
  const Eigen::Isometry3d T = C.inverse() * mountPose(g);
  g.mount_rotation = T.linear(), g.pan_axis_in_base = T.translation();
  return g;
}

Eigen::Isometry3d modelErrorTransform(const PanTiltGeometry& truth, const PanTiltGeometry& model) {
  return mountPose(model) * mountPose(truth).inverse();
}

Eigen::Vector3d randomModelTurn(double angle_rad, std::uint64_t seed) {
  if (!(angle_rad > 0)) return Eigen::Vector3d::Zero();
  std::mt19937_64 rng(seed * 6007 + 29);  // apart from trialModelError's draw
  return randomModelError(angle_rad, rng);
}

Eigen::Vector3d randomModelError(double length_m, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-9);
  return length_m * v.normalized();
}

Eigen::Vector3d trialModelError(double length_m, std::uint64_t seed) {
  if (!(length_m > 0)) return Eigen::Vector3d::Zero();
  std::mt19937_64 rng(seed * 7919 + 17);
  return randomModelError(length_m, rng);
}

}  // namespace vsgrasp
