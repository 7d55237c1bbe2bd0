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
// between the arm and the camera"). Poses and pointing both follow from it.
PanTiltGeometry withModelError(PanTiltGeometry g, const Eigen::Vector3d& model_error_m);

// Pan and tilt that point the optical axis at `target_in_base` (clipped to the limits).
Eigen::Vector2d panTiltLookingAt(const PanTiltGeometry& g, const Eigen::Vector3d& target_in_base);

// A vector of the given length in a uniformly random direction.
Eigen::Vector3d randomModelError(double length_m, std::mt19937_64& rng);
// The model error of trial `seed` (the simulated trials' draw; zero for length 0).
Eigen::Vector3d trialModelError(double length_m, std::uint64_t seed);

}  // namespace vsgrasp
