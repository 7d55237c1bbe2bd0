#pragma once
// Each block's own parameters, filled from the task's configuration (grasp.yaml with the
// method profile applied): the one place that knows which GraspConfig field goes where.
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/grasp/blocks/camera_focus.h"
#include "vsgrasp/grasp/blocks/grasp_sequencer.h"
#include "vsgrasp/grasp/blocks/gripper_track.h"
#include "vsgrasp/grasp/blocks/visual_servo.h"
#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

// `stops_along_approach`: the servo law's (VisualServo::stopsAlongApproach).
ApproachPlanParams approachPlanParams(const GraspConfig& c, bool stops_along_approach);
GripperTrackParams gripperTrackParams(const GraspConfig& c);
CameraFocusParams cameraFocusParams(const GraspConfig& c);
SequencerParams sequencerParams(const GraspConfig& c, bool gripper_tracked = true);
ServoParams servoParams(const GraspConfig& c);
// The servo of c.servo_law with its parameters; throws vsgrasp::Error when c has no such law.
VisualServo makeVisualServo(const GraspConfig& c, bool visual);

}  // namespace vsgrasp
