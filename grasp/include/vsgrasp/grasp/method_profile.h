#pragma once
// Method profiles (configs/profiles/*.yaml): the switches between the paper's
// method as written ("paper") and ours with its extensions ("vsgrasp", the
// default). Data, not code: an ablation is a profile file a script writes.
// The grasp-task switches go into GraspConfig (the blocks read them from there);
// the mount and epsilon go into the robot model; the simulation takes the mount, the
// pan-tilt home and the elbow preference (runSimTrial).
#include <Eigen/Core>
#include <optional>
#include <string>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

struct MethodProfile {
  std::string name;                   // the file's `name`, recorded with the results
  std::string source;                 // the file it came from
  bool finger_spaces_at_estimate{};   // track.finger_spaces: at_estimate (paper) | shifted_by_offset
  bool constant_search_margin{};      // track.search_margin: constant (paper) | growing
  bool finger_position_pixel_mean{};  // track.finger_position: pixel_mean (paper) | seen_faces
  bool arm_pose_on_arrival{};         // track.arm_pose: on_arrival (paper) | at_exposure
  double epsilon_m{};     // track.epsilon_m: the finger spaces' margin, replaces robot.yaml gripper.max_error_m
  std::string servo_law;  // servo.law: while_moving (paper) | stop_and_look (servo_law.h registry)
  Eigen::Vector3d pan_axis_in_base_m = Eigen::Vector3d::Zero();  // camera.pan_axis_in_base_m
  bool home_facing_placement{};                                  // camera.home: facing_placement (computed) | sim_yaml
  bool elbow_preference{};                                       // arm.elbow_preference
  // perception: fields of perception.yaml this profile sets (dotted paths to values),
  // e.g. the paper's perception as written; empty: perception.yaml as it is (ours).
  std::optional<ConfigNode> perception;
};

constexpr const char* kDefaultProfile = "vsgrasp";

// A profile name (configs/profiles/NAME.yaml in config_dir) or a path to a profile file
// (anything with a '/' or ending in .yaml/.yml). Throws vsgrasp::Error naming an unknown
// profile (with the known names) or the file and field of a bad value.
MethodProfile loadMethodProfile(const std::string& name_or_path, const std::string& config_dir);
MethodProfile parseMethodProfile(const ConfigNode& root);

// The profile's task switches into the config, its mount and epsilon into the robot model.
void applyMethodProfile(const MethodProfile& p, GraspConfig& c, RobotModel& robot);

// config_dir/perception.yaml with the profile's perception fields in place (every
// perception loader takes it). Throws naming the profile's file and key for a path
// that names no field of perception.yaml; a bad value is named by the loaders.
ConfigNode perceptionConfig(const std::string& config_dir, const MethodProfile& p);
// One line for people: "profile NAME (FILE): N perception.yaml fields set".
std::string describeProfile(const MethodProfile& p);

}  // namespace vsgrasp
