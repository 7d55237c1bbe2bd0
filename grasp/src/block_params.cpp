#include "vsgrasp/grasp/block_params.h"

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

ApproachPlanParams approachPlanParams(const GraspConfig& c, bool stops_along_approach) {
  ApproachPlanParams p;
  p.pre_grasp_distance_m = c.pre_grasp_distance_m, p.pre_grasp_height_m = c.pre_grasp_height_m;
  p.over_top_clearance_m = c.over_top_clearance_m, p.palm_clearance_m = c.palm_clearance_m;
  p.grasp_height_fraction = c.grasp_height_fraction, p.stop_spacing_m = c.stop_spacing_m;
  p.enclosing_spacing_per_slack = c.enclosing_spacing_per_slack, p.across_slack_fraction = c.across_slack_fraction;
  p.stops_along_approach = stops_along_approach;
  return p;
}

GripperTrackParams gripperTrackParams(const GraspConfig& c) {
  GripperTrackParams p;
  p.max_uncertainty_m = c.max_uncertainty_m, p.unseen_before_search_s = c.unseen_before_search_s;
  p.finger_spaces_at_estimate = c.finger_spaces_at_estimate;
  p.constant_search_margin = c.constant_search_margin;
  p.finger_position_pixel_mean = c.finger_position_pixel_mean;
  return p;
}

CameraFocusParams cameraFocusParams(const GraspConfig& c) { return {c.camera_focus, c.camera_deadband_rad}; }

SequencerParams sequencerParams(const GraspConfig& c, bool gripper_tracked) {
  SequencerParams p;
  p.gripper_tracked = gripper_tracked;
  p.detection_timeout_s = c.detection_timeout_s, p.arrival_timeout_s = c.arrival_timeout_s;
  p.close_time_s = c.close_time_s;
  p.lift_height_m = c.lift_height_m;
  p.lift_hold_s = c.lift_hold_s, p.lift_motion_timeout_s = c.lift_motion_timeout_s;
  return p;
}

ServoParams servoParams(const GraspConfig& c) {
  ServoParams p;
  p.tolerance_m = c.tolerance_m, p.waypoint_tolerance_m = c.waypoint_tolerance_m;
  p.max_correction_m = c.max_correction_m, p.reach_attempts = c.reach_attempts;
  return p;
}

VisualServo makeVisualServo(const GraspConfig& c, bool visual) {
  const auto law = c.servo_laws.find(c.servo_law);
  if (law == c.servo_laws.end())
    throw Error("servo.law '" + c.servo_law + "': no such law in the task's configuration (grasp.yaml servo." +
                c.servo_law + ")");
  const ServoParams p = servoParams(c);
  return VisualServo(law->second(p, visual), p);
}

}  // namespace vsgrasp
