#pragma once
// configs/sim.yaml: which scene, where objects go, the depth sensor model.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/sim/depth_sensor_model.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_clock.h"

namespace vsgrasp {

struct SimConfig {
  std::string scene_path;  // absolute
  std::string camera = "rgbd";
  Eigen::Vector2d placement_centre_m{0.60, 0.0};
  double placement_diameter_m = 0.20;
  double table_height_m = -0.05;
  Eigen::Vector3d park_m{3.0, 1.0, -0.75};
  bool database_all_objects = true;  // trials' database: every object's references (the paper), else the target's
  double distractor_ring_m = 0.20;   // distractors stand within this of the placement circle
  double distractor_corridor_half_width_m = 0.12;  // ... and this far from the base-to-target line (+ their radius)
  DepthSensorKind sensor_model = DepthSensorKind::structured_light;
  DepthSensorParams sensor;          // structured_light (Xtion)
  ActiveStereoParams active_stereo;  // active_stereo (D4xx)
  double rate_hz = 30;
  double pan_home_rad = -0.67, tilt_home_rad = 0.68;
  double pan_tilt_max_speed_rad_s = 2.0;
  ArmMotionParams arm_motion;
  ArmJoints arm_home_rad{};
  // The world (configs/worlds/NAME.yaml): the arm's error. How its outcomes are
  // judged (`judge`) is the referee's (grasp/experiments/sim_referee.h).
  std::string world = "harsh";  // its name (a file given by path: the path)
  ArmErrorParams arm_error;
  SimTimeParams time;  // the world's `camera` latency and `compute` (sim_clock.h)
  // Not from sim.yaml: a method profile's mount. The cell moves the scene's pan body (the
  // camera with it) and the mast geom under it here; empty: the scene's own.
  std::optional<Eigen::Vector3d> pan_axis_m;
};

// The worlds a config folder holds (configs/worlds/*.yaml), sorted.
std::vector<std::string> worldNames(const std::string& config_dir);
// `world`: a name in configs/worlds/, or a path to a world file (namedConfigFile,
// clouds/config.h). Throws vsgrasp::Error naming an unknown world and the known ones.
std::string worldFile(const std::string& config_dir, const std::string& world);
// sim.yaml, the world's file and robot.yaml's gripper (arm_motion.gripper). Throws
// vsgrasp::Error naming file and field.
SimConfig loadSimConfig(const std::string& config_dir, const std::string& world = "harsh");

}  // namespace vsgrasp
