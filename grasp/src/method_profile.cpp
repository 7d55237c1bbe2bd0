#include "vsgrasp/grasp/method_profile.h"

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

MethodProfile parseMethodProfile(const ConfigNode& root) {
  MethodProfile p;
  p.source = root.file();
  p.name = root.text("name");
  if (p.name.empty()) root.fail("name", "must not be empty");
  const ConfigNode tr = root.child("track");
  p.finger_spaces_at_estimate = tr.choice("finger_spaces", {"at_estimate", "shifted_by_offset"}) == "at_estimate";
  p.constant_search_margin = tr.choice("search_margin", {"constant", "growing"}) == "constant";
  p.finger_position_pixel_mean = tr.choice("finger_position", {"pixel_mean", "seen_faces"}) == "pixel_mean";
  p.arm_pose_on_arrival = tr.choice("arm_pose", {"on_arrival", "at_exposure"}) == "on_arrival";
  p.epsilon_m = tr.number("epsilon_m", 0.0, 0.3);  // the range robot.yaml's gripper.max_error_m takes
  tr.rejectUnknownKeys();
  const ConfigNode sv = root.child("servo");
  p.servo_law = sv.text("law");
  checkServoLaw(p.servo_law, sv, "law");
  sv.rejectUnknownKeys();
  const ConfigNode cam = root.child("camera");
  const auto axis = cam.numbers("pan_axis_in_base_m", 3, 3, -5.0, 5.0);
  p.pan_axis_in_base_m = {axis[0], axis[1], axis[2]};
  p.home_facing_placement = cam.choice("home", {"facing_placement", "sim_yaml"}) == "facing_placement";
  cam.rejectUnknownKeys();
  const ConfigNode arm = root.child("arm");
  p.elbow_preference = arm.flag("elbow_preference");
  arm.rejectUnknownKeys();
  root.allow("perception");
  if (root.has("perception")) p.perception = root.child("perception");
  root.rejectUnknownKeys();
  return p;
}

MethodProfile loadMethodProfile(const std::string& name_or_path, const std::string& config_dir) {
  return parseMethodProfile(ConfigNode::loadFile(namedConfigFile(config_dir + "/profiles", name_or_path, "profile")));
}

ConfigNode perceptionConfig(const std::string& config_dir, const MethodProfile& p) {
  const ConfigNode file = ConfigNode::loadFile(config_dir + "/perception.yaml");
  return p.perception ? file.withOverrides(*p.perception) : file;
}

std::string describeProfile(const MethodProfile& p) {
  const std::size_t n = p.perception ? p.perception->keys().size() : 0;
  return "profile " + p.name + " (" + p.source + "): " +
         (n ? std::to_string(n) + " perception.yaml field" + (n == 1 ? "" : "s") + " set"
            : std::string("perception.yaml as it is"));
}

void applyMethodProfile(const MethodProfile& p, GraspConfig& c, RobotModel& robot) {
  c.finger_spaces_at_estimate = p.finger_spaces_at_estimate;
  c.constant_search_margin = p.constant_search_margin;
  c.servo_law = p.servo_law;
  c.finger_position_pixel_mean = p.finger_position_pixel_mean;
  c.arm_pose_on_arrival = p.arm_pose_on_arrival;
  robot.pan_tilt.pan_axis_in_base = p.pan_axis_in_base_m;
  robot.gripper.max_error_m = p.epsilon_m;
}

}  // namespace vsgrasp
