#include "vsgrasp/grasp/grasp_config.h"

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/fault_injection.h"

namespace vsgrasp {

namespace {

void loadApproach(const ConfigNode& a, GraspConfig& c) {
  c.pre_grasp_distance_m = a.number("pre_grasp_distance_m", 0.0, 0.5);
  c.pre_grasp_height_m = a.number("pre_grasp_height_m", 0.0, 0.5);
  c.over_top_clearance_m = a.number("over_top_clearance_m", 0.0, 0.5);
  c.palm_clearance_m = a.number("palm_clearance_m", 0.0, 0.1);
  c.grasp_height_fraction = a.number("grasp_height_fraction", 0.05, 0.95);
  c.stop_spacing_m = a.number("stop_spacing_m", 0.005, 0.5);
  c.enclosing_spacing_per_slack = a.number("enclosing_spacing_per_slack", 0.0, 100.0);
  a.rejectUnknownKeys();
}

void loadServo(const ConfigNode& s, GraspConfig& c) {
  c.tolerance_m = s.number("tolerance_m", 0.0005, 0.1);
  c.waypoint_tolerance_m = s.number("waypoint_tolerance_m", 0.0005, 0.2);
  c.across_slack_fraction = s.number("across_slack_fraction", 0.05, 1.0);
  c.max_uncertainty_m = s.number("max_uncertainty_m", 0.001, 1.0);
  c.max_correction_m = s.number("max_correction_m", 0.001, 0.5);
  c.reach_attempts = s.integer("reach_attempts", 1, 20);
  c.servo_laws = parseServoLaws(s);
  s.rejectUnknownKeys();
}

void loadCloseAndLift(const ConfigNode& cl, const ConfigNode& l, GraspConfig& c) {
  c.close_margin_m = cl.number("margin_m", 0.0, 0.05);
  c.close_time_s = cl.number("time_s", 0.05, 30);
  cl.rejectUnknownKeys();
  c.lift_height_m = l.number("height_m", 0.01, 0.5);
  c.lift_success_height_m = l.number("success_height_m", 0.0, 0.5);
  if (c.lift_success_height_m > c.lift_height_m) l.fail("success_height_m", "must not exceed height_m");
  c.lift_hold_s = l.number("hold_s", 0.0, 30);
  c.lift_motion_timeout_s = l.number("motion_timeout_s", 0.1, 600);
  l.rejectUnknownKeys();
}

}  // namespace

GraspConfig loadGraspConfig(const std::string& path) {
  const ConfigNode root = ConfigNode::loadFile(path);
  GraspConfig c;
  c.detection_timeout_s = root.number("detection_timeout_s", 0.1, 3600);
  c.arrival_timeout_s = root.number("arrival_timeout_s", 0.1, 3600);
  loadApproach(root.child("approach"), c);
  loadServo(root.child("servo"), c);
  const ConfigNode tr = root.child("track");
  c.unseen_before_search_s = tr.number("unseen_before_search_s", 0.0, 10.0);
  tr.rejectUnknownKeys();
  loadCloseAndLift(root.child("close"), root.child("lift"), c);
  const ConfigNode cam = root.child("camera");
  c.camera_focus = cam.flag("focus");
  c.camera_deadband_rad = cam.number("deadband_rad", 0.0, 1.0);
  cam.rejectUnknownKeys();
  const ConfigNode ws = root.child("workspace");
  const std::vector<double> lo = ws.numbers("min_m", 3, 3, -10, 10), hi = ws.numbers("max_m", 3, 3, -10, 10);
  c.workspace.min_m = Eigen::Vector3d(lo[0], lo[1], lo[2]);
  c.workspace.max_m = Eigen::Vector3d(hi[0], hi[1], hi[2]);
  if (!(c.workspace.min_m.array() < c.workspace.max_m.array()).all())
    ws.fail("max_m", "must be above min_m on every axis");
  ws.rejectUnknownKeys();
  c.watchdog_s = root.number("watchdog_s", 0.05, 60);
  c.frame_max_age_s = root.number("frame_max_age_s", 0.0, 10);
  c.faults = root.text("faults");
  try {
    parseFaultSpec(c.faults);
  } catch (const Error& e) {
    root.fail("faults", e.what());
  }
  root.rejectUnknownKeys();
  return c;
}

const char* toString(GraspMethod m) { return m == GraspMethod::VGG ? "vgg" : "nvgg"; }
GraspMethod parseGraspMethod(const std::string& s) {
  if (s == "vgg" || s == "VGG") return GraspMethod::VGG;
  if (s == "nvgg" || s == "NVGG") return GraspMethod::NVGG;
  throw Error("unknown grasp method '" + s + "' (expected vgg or nvgg)");
}

const char* toString(Outcome o) {
  switch (o) {
    case Outcome::ObjectNotDetected:
      return "object not detected";
    case Outcome::GripperLost:
      return "gripper lost";
    case Outcome::GraspingFailed:
      return "grasping failed";
    case Outcome::LiftingFailed:
      return "lifting failed";
    case Outcome::ObjectTouched:
      return "object touched";
    case Outcome::ObjectNotTouched:
      return "object not touched";
    case Outcome::Error:
      return "error";
    case Outcome::WatchdogStop:
      return "stopped by watchdog";
  }
  return "?";
}
Outcome parseOutcome(const std::string& s) {
  for (int i = 0; i < kOutcomes; ++i)
    if (s == toString(Outcome(i))) return Outcome(i);
  throw Error("unknown outcome '" + s + "'");
}
bool isSuccess(Outcome o) { return o == Outcome::ObjectTouched || o == Outcome::ObjectNotTouched; }

const char* toString(Phase p) {
  switch (p) {
    case Phase::Detect:
      return "detect";
    case Phase::Approach:
      return "approach";
    case Phase::Close:
      return "close";
    case Phase::Lift:
      return "lift";
    case Phase::Done:
      return "done";
  }
  return "?";
}

}  // namespace vsgrasp
