#pragma once
// Nominal kinematics of the pan-tilt camera mount: where the controller
// believes the camera is, from the measured pan and tilt and the robot model.
// On real hardware this is the only source of a frame's camera pose.
#include <Eigen/Geometry>
#include <random>

#include "vsgrasp/clouds/catalog.h"

namespace vsgrasp {

// Optical frame (x right, y down, z forward) in the arm's base frame. At zero
// pan and tilt the camera looks along +x; positive tilt looks down.
Eigen::Isometry3d cameraPoseInBase(const PanTiltGeometry& g, double pan_rad, double tilt_rad);

// The mount as a wrong model sees it: `model_error_m` added to the camera-arm
// translation (paper section VII: "errors were introduced in the distance
// between the arm and the camera") and, beyond the paper, its base turned by the
// rotation vector `turn_rad` about the pan-axis point. Poses and pointing both follow.
PanTiltGeometry withModelError(PanTiltGeometry g, const Eigen::Vector3d& model_error_m,
                               const Eigen::Vector3d& turn_rad = Eigen::Vector3d::Zero());

// The mount's base in the arm's base frame: at pan_axis_in_base, turned by mount_rotation.
Eigen::Isometry3d mountPose(const PanTiltGeometry& g);
// A camera-arm error as a transform of the base frame: C maps where a point really is to
// where the `model` sees it through the camera, C = mount(model) * mount(truth)^-1.
Eigen::Isometry3d modelErrorTransform(const PanTiltGeometry& truth, const PanTiltGeometry& model);
// The mount `g` with the error C taken out (mount(result) = C^-1 * mount(g)): with C the
// model error of `g`, the result is the truth.
PanTiltGeometry correctedMount(PanTiltGeometry g, const Eigen::Isometry3d& C);

// Pan and tilt that point the optical axis at `target_in_base` (clipped to the limits).
Eigen::Vector2d panTiltLookingAt(const PanTiltGeometry& g, const Eigen::Vector3d& target_in_base);

// A vector of the given length in a uniformly random direction.
Eigen::Vector3d randomModelError(double length_m, std::mt19937_64& rng);
// The model error of trial `seed` (the simulated trials' draw; zero for length 0).
Eigen::Vector3d trialModelError(double length_m, std::uint64_t seed);
// A rotation vector of the given angle about an axis drawn from `seed` (zero for angle 0).
Eigen::Vector3d randomModelTurn(double angle_rad, std::uint64_t seed);

}  // namespace vsgrasp
