#include "vsgrasp/grasp/method_profile.h"

#include <algorithm>
#include <filesystem>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {

bool looksLikePath(const std::string& s) {
  auto ends = [&](const std::string& e) { return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0; };
  return s.find('/') != std::string::npos || ends(".yaml") || ends(".yml");
}

std::string knownProfiles(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none in " + dir.string() : s;
}

}  // namespace

MethodProfile parseMethodProfile(const ConfigNode& root) {
  MethodProfile p;
  p.source = root.file();
  p.name = root.text("name");
  if (p.name.empty()) root.fail("name", "must not be empty");
  const ConfigNode tr = root.child("track");
  p.finger_spaces_at_estimate = tr.choice("finger_spaces", {"at_estimate", "shifted_by_offset"}) == "at_estimate";
  p.constant_search_margin = tr.choice("search_margin", {"constant", "growing"}) == "constant";
  tr.rejectUnknownKeys();
  const ConfigNode sv = root.child("servo");
  p.servo_while_moving = sv.choice("mode", {"while_moving", "stop_and_look"}) == "while_moving";
  sv.rejectUnknownKeys();
  const ConfigNode cam = root.child("camera");
  const auto axis = cam.numbers("pan_axis_in_base_m", 3, 3, -5.0, 5.0);
  p.pan_axis_in_base_m = {axis[0], axis[1], axis[2]};
  p.home_facing_placement = cam.choice("home", {"facing_placement", "sim_yaml"}) == "facing_placement";
  cam.rejectUnknownKeys();
  const ConfigNode arm = root.child("arm");
  p.elbow_preference = arm.flag("elbow_preference");
  arm.rejectUnknownKeys();
  root.rejectUnknownKeys();
  return p;
}

MethodProfile loadMethodProfile(const std::string& name_or_path, const std::string& config_dir) {
  if (name_or_path.empty()) throw Error("profile: empty name (expected a name such as paper or vsgrasp, or a path)");
  const fs::path dir = fs::path(config_dir) / "profiles";
  fs::path file = looksLikePath(name_or_path) ? fs::path(name_or_path) : dir / (name_or_path + ".yaml");
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    if (looksLikePath(name_or_path)) throw Error("profile file '" + name_or_path + "': not found");
    throw Error("unknown profile '" + name_or_path + "' (known: " + knownProfiles(dir) +
                "; or give the path to a profile YAML file)");
  }
  return parseMethodProfile(ConfigNode::loadFile(file.string()));
}

void applyMethodProfile(const MethodProfile& p, GraspConfig& c, RobotModel& robot) {
  c.finger_spaces_at_estimate = p.finger_spaces_at_estimate;
  c.constant_search_margin = p.constant_search_margin;
  c.servo_while_moving = p.servo_while_moving;
  robot.pan_tilt.pan_axis_in_base = p.pan_axis_in_base_m;
}

}  // namespace vsgrasp
