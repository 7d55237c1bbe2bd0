#include "vsgrasp/clouds/catalog.h"

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

CameraConfig parseCameraConfig(const ConfigNode& root) {
  CameraConfig c;
  c.name = root.text("name");
  const ConfigNode k = root.child("intrinsics");
  c.intrinsics.width = k.integer("width_px", 16, 8192);
  c.intrinsics.height = k.integer("height_px", 16, 8192);
  c.intrinsics.fx = k.number("fx_px", 1.0, 1e5);
  c.intrinsics.fy = k.number("fy_px", 1.0, 1e5);
  c.intrinsics.cx = k.number("cx_px", 0.0, c.intrinsics.width);
  c.intrinsics.cy = k.number("cy_px", 0.0, c.intrinsics.height);
  c.intrinsics.distortion_model = k.choice("distortion_model", {"plumb_bob", "none"});
  c.intrinsics.distortion = k.numbers("distortion", 0, 5, -10.0, 10.0);
  k.rejectUnknownKeys();
  c.rate_hz = root.number("rate_hz", 0.1, 1000.0);
  c.min_range_m = root.number("min_range_m", 0.0, 100.0);
  c.max_range_m = root.number("max_range_m", 0.0, 100.0);
  if (c.max_range_m <= c.min_range_m) root.fail("max_range_m", "must be greater than min_range_m");
  root.rejectUnknownKeys();
  return c;
}

CameraConfig loadCameraConfig(const std::string& path) { return parseCameraConfig(ConfigNode::loadFile(path)); }

namespace {

// Named entries of a catalog: "a, b, c", and lookup by name with an error
// listing them.
template <typename T>
std::string namesOf(const std::vector<T>& items) {
  std::string s;
  for (const auto& x : items) s += (s.empty() ? "" : ", ") + x.name;
  return s;
}

template <typename T>
const T& findByName(const std::vector<T>& items, const std::string& name, const std::string& what) {
  for (const auto& x : items)
    if (x.name == name) return x;
  throw Error("unknown " + what + " '" + name + "'; known " + what + "s: " + namesOf(items));
}

// Entry names are one word, unique in their catalog.
template <typename T>
void checkName(const ConfigNode& n, const std::vector<T>& earlier, const std::string& name, const std::string& what) {
  if (name.empty() || name.find_first_of(" \t/\\") != std::string::npos)
    n.fail("name", "must be a non-empty word without spaces or slashes");
  for (const auto& other : earlier)
    if (other.name == name) n.fail("name", "duplicate " + what + " name '" + name + "'");
}

}  // namespace

const ObjectSpec& ObjectCatalog::find(const std::string& name) const { return findByName(objects, name, "object"); }
std::string ObjectCatalog::names() const { return namesOf(objects); }
const ObjectSpec& ObjectCatalog::defaultObject() const {
  if (default_object.empty()) throw Error("object catalog: no default_object");
  return find(default_object);
}

ObjectCatalog parseObjectCatalog(const ConfigNode& root) {
  ObjectCatalog cat;
  for (const ConfigNode& n : root.list("objects")) {
    ObjectSpec o;
    o.name = n.text("name");
    checkName(n, cat.objects, o.name, "object");
    o.diameter_m = n.number("diameter_m", 0.005, 0.5);
    o.height_m = n.number("height_m", 0.01, 1.0);
    o.mass_kg = n.number("mass_kg", 0.001, 10.0);
    o.colour = n.text("colour");
    n.rejectUnknownKeys();
    cat.objects.push_back(o);
  }
  if (cat.objects.empty()) root.fail("objects", "must list at least one object");
  cat.default_object = root.text("default_object");
  if (std::none_of(cat.objects.begin(), cat.objects.end(),
                   [&](const ObjectSpec& o) { return o.name == cat.default_object; }))
    root.fail("default_object", "'" + cat.default_object + "' is not one of the objects (" + cat.names() + ")");
  root.rejectUnknownKeys();
  return cat;
}

ObjectCatalog loadObjectCatalog(const std::string& path) { return parseObjectCatalog(ConfigNode::loadFile(path)); }

std::string defaultObjectName(const std::string& config_dir) {
  return loadObjectCatalog(config_dir + "/objects.yaml").defaultObject().name;
}

const CameraProfile& CameraProfileCatalog::find(const std::string& name) const {
  return findByName(profiles, name, "camera profile");
}
std::string CameraProfileCatalog::names() const { return namesOf(profiles); }

CameraProfileCatalog parseCameraProfiles(const ConfigNode& root) {
  CameraProfileCatalog cat;
  for (const ConfigNode& n : root.list("profiles")) {
    CameraProfile p;
    p.name = n.text("name");
    checkName(n, cat.profiles, p.name, "camera profile");
    p.technology = n.choice("technology", {"structured_light", "active_stereo", "passive_stereo"});
    p.depth_noise_mm_at_1m = n.number("depth_noise_mm_at_1m", 0.01, 100.0);
    p.intrinsics.width = n.integer("width_px", 16, 8192);
    p.intrinsics.height = n.integer("height_px", 16, 8192);
    p.intrinsics.fx = n.number("fx_px", 1.0, 100000.0);
    p.intrinsics.fy = n.number("fy_px", 1.0, 100000.0);
    p.intrinsics.cx = n.number("cx_px", -100000.0, 100000.0);
    p.intrinsics.cy = n.number("cy_px", -100000.0, 100000.0);
    p.min_range_m = n.number("min_range_m", 0.0, 100.0);
    p.max_range_m = n.number("max_range_m", 0.0, 100.0);
    if (p.max_range_m <= p.min_range_m) n.fail("max_range_m", "must be > min_range_m");
    n.rejectUnknownKeys();
    cat.profiles.push_back(p);
  }
  if (cat.profiles.empty()) root.fail("profiles", "must list at least one camera profile");
  root.rejectUnknownKeys();
  return cat;
}

CameraProfileCatalog loadCameraProfiles(const std::string& path) {
  return parseCameraProfiles(ConfigNode::loadFile(path));
}

namespace {
Eigen::Vector3d vec3(const ConfigNode& n, const std::string& key, double limit) {
  const auto v = n.numbers(key, 3, 3, -limit, limit);
  return {v[0], v[1], v[2]};
}
}  // namespace

RobotModel parseRobotModel(const ConfigNode& root) {
  RobotModel r;
  r.name = root.text("name");
  const ConfigNode arm = root.child("arm");
  r.arm_dof = arm.integer("dof", 6, 7);
  r.arm_reach_m = arm.number("reach_m", 0.1, 3.0);
  r.arm_position_error_m = arm.number("position_error_m", 0.0, 0.2);
  arm.rejectUnknownKeys();

  const ConfigNode g = root.child("gripper");
  r.gripper.width_m = g.number("width_m", 0.01, 0.5);
  r.gripper.finger_width_m = g.number("finger_width_m", 0.002, 0.2);
  r.gripper.finger_thickness_m = g.number("finger_thickness_m", 0.002, 0.2);
  r.gripper.finger_length_m = g.number("finger_length_m", 0.005, 0.3);
  r.gripper.max_opening_m = g.number("max_opening_m", 0.01, 0.5);
  r.gripper.max_error_m = g.number("max_error_m", 0.0, 0.3);
  if (r.gripper.finger_width_m >= r.gripper.width_m) g.fail("finger_width_m", "must be smaller than width_m");
  g.rejectUnknownKeys();

  const ConfigNode pt = root.child("pan_tilt");
  r.pan_tilt.pan_axis_in_base = vec3(pt, "pan_axis_in_base_m", 5.0);
  r.pan_tilt.tilt_height_m = pt.number("tilt_height_m", 0.0, 1.0);
  r.pan_tilt.camera_in_tilt = vec3(pt, "camera_in_tilt_m", 1.0);
  r.pan_tilt.pan_min_rad = pt.number("pan_min_rad", -M_PI, M_PI);
  r.pan_tilt.pan_max_rad = pt.number("pan_max_rad", -M_PI, M_PI);
  r.pan_tilt.tilt_min_rad = pt.number("tilt_min_rad", -M_PI / 2, M_PI / 2);
  r.pan_tilt.tilt_max_rad = pt.number("tilt_max_rad", -M_PI / 2, M_PI / 2);
  r.pan_tilt.max_speed_rad_s = pt.number("max_speed_rad_s", 0.01, 20.0);
  if (r.pan_tilt.pan_max_rad <= r.pan_tilt.pan_min_rad) pt.fail("pan_max_rad", "must be greater than pan_min_rad");
  if (r.pan_tilt.tilt_max_rad <= r.pan_tilt.tilt_min_rad) pt.fail("tilt_max_rad", "must be greater than tilt_min_rad");
  pt.rejectUnknownKeys();
  root.rejectUnknownKeys();
  return r;
}

RobotModel loadRobotModel(const std::string& path) { return parseRobotModel(ConfigNode::loadFile(path)); }

}  // namespace vsgrasp
