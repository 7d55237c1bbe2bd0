#pragma once
// configs/sim.yaml: which scene, where objects go, the depth sensor model.
#include <Eigen/Core>
#include <optional>
#include <string>

#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/depth_sensor_model.h"

namespace vsgrasp {

// When the simulated judge calls a grasp failed before the lift (sim.yaml `referee`).
struct RefereeParams {
  double max_tilt_rad = 0;  // the object's axis tilted more than this: knocked over
  double max_push_m = 0;    // its base pushed farther than this on the table
};

struct SimConfig {
  std::string scene_path;  // absolute
  std::string camera = "rgbd";
  Eigen::Vector2d placement_centre_m{0.60, 0.0};
  double placement_diameter_m = 0.20;
  double table_height_m = -0.05;
  Eigen::Vector3d park_m{3.0, 1.0, -0.75};
  DepthSensorKind sensor_model = DepthSensorKind::structured_light;
  DepthSensorParams sensor;          // structured_light (Xtion)
  ActiveStereoParams active_stereo;  // active_stereo (D4xx)
  double rate_hz = 30;
  double pan_home_rad = -0.67, tilt_home_rad = 0.68;
  double pan_tilt_max_speed_rad_s = 2.0;
  ArmMotionParams arm_motion;
  ArmJoints arm_home_rad{};
  ArmErrorParams arm_error;
  RefereeParams referee;
  // Not from sim.yaml: a method profile's mount. The cell moves the scene's pan body (the
  // camera with it) and the mast geom under it here; empty: the scene's own.
  std::optional<Eigen::Vector3d> pan_axis_m;
};

// Throws vsgrasp::Error naming file and field.
SimConfig loadSimConfig(const std::string& config_dir);

}  // namespace vsgrasp
