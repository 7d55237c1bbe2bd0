#pragma once
// Typed configuration shared by every library: camera, objects, robot model.
// Loaded from configs/*.yaml through the validating ConfigNode reader.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "vsgrasp/clouds/camera.h"

namespace vsgrasp {

class ConfigNode;

struct CameraConfig {
  std::string name;
  PinholeIntrinsics intrinsics;
  double rate_hz = 30.0;
  double min_range_m = 0.5, max_range_m = 3.5;
};
CameraConfig loadCameraConfig(const std::string& path);
CameraConfig parseCameraConfig(const ConfigNode& root);

// What the ROI stage needs to know of a depth sensor it has not measured:
// its technology and nominal depth noise (the fallback when a frame has no
// supporting plane to estimate the noise on), its native grid (for
// re-organising point lists) and range. configs/camera_profiles.yaml.
struct CameraProfile {
  std::string name;
  std::string technology;             // structured_light | active_stereo | passive_stereo
  double depth_noise_mm_at_1m = 2.0;  // white-equivalent depth noise at 1 m, as `vsgrasp segment` reports it
  PinholeIntrinsics intrinsics;       // native depth grid
  double min_range_m = 0.5, max_range_m = 4.0;
};
class CameraProfileCatalog {
 public:
  std::vector<CameraProfile> profiles;
  // Throws vsgrasp::Error listing the known names when `name` is unknown.
  const CameraProfile& find(const std::string& name) const;
  std::string names() const;
};
CameraProfileCatalog loadCameraProfiles(const std::string& path);
CameraProfileCatalog parseCameraProfiles(const ConfigNode& root);

// A graspable, mostly cylindrical object (the paper's assumption).
struct ObjectSpec {
  std::string name;
  double diameter_m = 0.0;
  double height_m = 0.0;
  double mass_kg = 0.0;
  std::string colour;  // free text: what the label looks like
};

class ObjectCatalog {
 public:
  std::vector<ObjectSpec> objects;
  std::string default_object;  // objects.yaml default_object: grasped when no object is named
  // Throws vsgrasp::Error listing the known names when `name` is unknown.
  const ObjectSpec& find(const std::string& name) const;
  // The default object; throws vsgrasp::Error when the catalog names none.
  const ObjectSpec& defaultObject() const;
  // `name`, or the default object's name when `name` is empty.
  std::string nameOr(const std::string& name) const { return name.empty() ? defaultObject().name : name; }
  std::string names() const;  // "a, b, c"
};
ObjectCatalog loadObjectCatalog(const std::string& path);
ObjectCatalog parseObjectCatalog(const ConfigNode& root);
// The object grasped when none is named: `config_dir`/objects.yaml's default_object.
std::string defaultObjectName(const std::string& config_dir);

// Geometry of the paper's robot that the perception and control code rely on.
// Frames: `base` is the arm's base (x forward, z up); the pan-tilt sits on the
// same platform. The gripper basis G has its origin between the finger tips'
// roots, z pointing from the fingertips back to the wrist (fingers occupy
// z in [-f_l, 0]), x across the opening (paper Eq. FingerPosWithMargin).
struct GripperGeometry {
  double width_m = 0.0;             // g_w: distance between finger centres when open
  double finger_width_m = 0.0;      // f_w
  double finger_thickness_m = 0.0;  // f_t
  double finger_length_m = 0.0;     // f_l
  double max_opening_m = 0.0;
  double max_error_m = 0.0;  // epsilon: margin added to the finger spaces
};

struct PanTiltGeometry {
  Eigen::Vector3d pan_axis_in_base = Eigen::Vector3d::Zero();  // point on pan axis, m
  // The mount's base turned about pan_axis_in_base (identity: the pan axis along base z). Not in
  // robot.yaml: a model error's rotation or a camera-arm calibration sets it (camera_mount.h).
  Eigen::Matrix3d mount_rotation = Eigen::Matrix3d::Identity();
  double tilt_height_m = 0.0;                                // tilt axis above the pan joint
  Eigen::Vector3d camera_in_tilt = Eigen::Vector3d::Zero();  // optical centre in tilt frame, m
  double pan_min_rad = 0.0, pan_max_rad = 0.0;
  double tilt_min_rad = 0.0, tilt_max_rad = 0.0;
  double max_speed_rad_s = 0.0;
};

struct RobotModel {
  std::string name;
  int arm_dof = 7;
  double arm_reach_m = 0.0;
  double arm_position_error_m = 0.0;  // nominal non-repeatable error (~3 cm)
  GripperGeometry gripper;
  PanTiltGeometry pan_tilt;
};
RobotModel loadRobotModel(const std::string& path);
RobotModel parseRobotModel(const ConfigNode& root);

}  // namespace vsgrasp
