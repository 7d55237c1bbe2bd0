#include "vsgrasp/sim/sim_config.h"

#include <filesystem>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"

namespace vsgrasp {

std::vector<std::string> worldNames(const std::string& dir) { return namedConfigs(dir + "/worlds"); }

std::string worldFile(const std::string& dir, const std::string& world) {
  return namedConfigFile(dir + "/worlds", world, "world");
}

SimConfig loadSimConfig(const std::string& dir, const std::string& world) {
  const ConfigNode root = ConfigNode::loadFile(dir + "/sim.yaml");
  SimConfig c;
  c.scene_path = (std::filesystem::path(dir) / root.text("scene")).string();
  c.camera = root.text("camera");
  const ConfigNode pl = root.child("placement");
  const auto centre = pl.numbers("centre_m", 2, 2, -5, 5);
  c.placement_centre_m = {centre[0], centre[1]};
  c.placement_diameter_m = pl.number("diameter_m", 0.0, 2.0);
  c.table_height_m = pl.number("table_height_m", -2.0, 2.0);
  const auto park = pl.numbers("park_m", 3, 3, -50, 50);
  c.park_m = {park[0], park[1], park[2]};
  pl.rejectUnknownKeys();
  c.database_all_objects = root.flag("database_all_objects");
  const ConfigNode dis = root.child("distractors");
  c.distractor_ring_m = dis.number("ring_m", 0.01, 2.0);
  c.distractor_corridor_half_width_m = dis.number("corridor_half_width_m", 0.0, 1.0);
  dis.rejectUnknownKeys();
  const ConfigNode s = root.child("sensor");
  c.sensor_model = parseDepthSensorKind(s.choice("model", {"structured_light", "active_stereo"}));
  c.rate_hz = s.number("rate_hz", 0.1, 1000);
  c.sensor = parseDepthSensorParams(s.child("structured_light"));
  c.active_stereo = parseActiveStereoParams(s.child("active_stereo"));
  s.rejectUnknownKeys();
  const auto home = root.numbers("pan_tilt_home_rad", 2, 2, -3.2, 3.2);
  c.pan_home_rad = home[0];
  c.tilt_home_rad = home[1];
  const ConfigNode arm = root.child("arm");
  arm.allow("home_rad");
  const auto home_q = arm.numbers("home_rad", kArmJoints, kArmJoints, -3.2, 3.2);
  std::copy(home_q.begin(), home_q.end(), c.arm_home_rad.begin());
  c.arm_motion = parseArmMotionParams(arm);
  c.pan_tilt_max_speed_rad_s = root.number("pan_tilt_max_speed_rad_s", 0.01, 20);
  root.rejectUnknownKeys();
  const ConfigNode w = ConfigNode::loadFile(worldFile(dir, world));
  c.world = world;
  c.arm_error = parseArmErrorParams(w.child("arm_error"));
  c.time = parseSimTimeParams(w);
  w.allow("judge");  // the referee's rules: loadWorldJudge (grasp/experiments)
  w.rejectUnknownKeys();
  c.arm_motion.gripper = loadRobotModel(dir + "/robot.yaml").gripper;  // the gripper's only source
  return c;
}

}  // namespace vsgrasp
