#pragma once
// The grasp task of the paper's experiments: detect the object, estimate its
// position until reliable, approach perpendicular to its axis, close, lift.
// A thin loop over explicit blocks (grasp/blocks/: ObjectLocaliser, ApproachPlan,
// GripperTrack, CameraFocus, VisualServo, GraspSequencer): read the drivers, step
// the blocks, send their commands.
// It runs on the driver interfaces only (RgbdCamera, Arm, PanTilt), so the
// same code drives the simulation and real hardware; a GraspReferee (the
// simulation's contacts, or an operator) tells how it ended.
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/grasp/blocks/approach_plan.h"
#include "vsgrasp/grasp/blocks/camera_arm_calibration.h"
#include "vsgrasp/grasp/blocks/object_localiser.h"
#include "vsgrasp/grasp/grasp_config.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/object_detector.h"

namespace vsgrasp {

// What the referee is asked and told. The simulation answers from its
// contacts and object pose; on a real robot an operator would.
class GraspReferee {
 public:
  virtual ~GraspReferee() = default;
  virtual void onPhase(Phase) {}
  virtual void onFrame() {}  // once per control step: watch for contacts
  virtual bool touchedBeforeClosing() const = 0;
  virtual bool objectKnockedOver() const = 0;  // collision on the way
  virtual bool heldByBothFingers() const = 0;
  virtual double objectRise_m() const = 0;  // since the start of the trial
  // After the lift: the object was lifted. By default held by both fingers and risen
  // at least success_height_m (grasp.yaml lift.success_height_m); a world's judge may
  // read it as the paper does (GraspJudge, JudgeParams::lift_success).
  virtual bool objectLifted(double success_height_m) const {
    return heldByBothFingers() && objectRise_m() >= success_height_m;
  }
};

// One control step, for the run log and the progress display.
struct StepRecord {
  double time_s = 0;
  Phase phase = Phase::Detect;
  // Pan and tilt (rad) at the frame's exposure, the pose its T_base_camera was made from
  // (interpolated in the mount's stamped history; the mount is read after the frame).
  Eigen::Vector2d pan_tilt_rad = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector3d> object;  // base frame (the model's)
  double object_q = 0;
  bool object_reliable = false;
  int detections = 0;
  std::vector<RoiInBase> rois;             // Detect: this frame's ROIs of the object's size (base frame)
  std::optional<Eigen::Vector3d> gripper;  // Kalman (VGG) or controller (NVGG) grasp centre
  Eigen::Matrix3d gripper_cov = Eigen::Matrix3d::Zero();
  int fingers_seen = 0;
  std::string gripper_failure;
  Eigen::Vector3d commanded = Eigen::Vector3d::Zero();  // grasp centre as requested from the arm
  Eigen::Vector3d estimated = Eigen::Vector3d::Zero();  // grasp centre by the controller's estimate (joint readings)
  std::optional<Eigen::Vector3d> true_gripper;          // the simulation only: where the grasp centre really is
  std::optional<Eigen::Vector3d> true_object;           // the simulation only: where the target object's base really is
  std::optional<Eigen::Vector3d> target;                // where the grasp centre should go
  bool waiting = false;                                 // stopped on uncertainty
  // VGG, the track confident and the arm at rest: the gripper seen through the nominal model
  // (GraspTaskInputs::calibration put back) against the arm's own pose, for CameraArmCalibration.
  std::optional<CameraArmObservation> calibration_sample;
  double perception_ms = 0;
  // Faults (issue 18). Why this step's frame was not used, "" when it was ("dropped", "frozen",
  // "late", "no depth": frameFault in fault_injection.h; time_s is then the mount's clock);
  // the task time of the last valid frame (0, the start, before the first); whether the
  // watchdog stopped the arm in this step (the log's last step then); the pose commands
  // refused in this step as outside the workspace (GraspConfig::workspace).
  std::string frame_fault;
  double last_valid_frame_s = 0;
  bool watchdog_stop = false;
  int workspace_refusals = 0;
};

struct GraspResult {
  Outcome outcome = Outcome::Error;
  std::string error;  // for Outcome::Error and WatchdogStop: what failed
  double time_s = 0, detect_time_s = -1;
  double final_error_m = -1;  // |target - visual (or nominal) gripper| at closing
  int corrections = 0, waits = 0;
  int unreachable = 0;           // correction requests the arm refused as out of reach
  int workspace_violations = 0;  // pose commands refused before the arm as outside config.workspace
  int invalid_frames = 0;        // frames not used (StepRecord::frame_fault)
  // Outcome::WatchdogStop: the task time of the last valid frame (0: none, the start) and
  // of the control step that stopped the arm; -1 otherwise.
  double last_valid_frame_s = -1, watchdog_stop_s = -1;
};

struct GraspTaskInputs {
  GraspConfig config;
  RobotModel robot;
  ObjectSpec object;
  DetectorParams detector;
  PositionFilterParams position_filter;
  GripperTrackerParams gripper;
  GraspMethod method = GraspMethod::VGG;
  Eigen::Vector3d model_error_m = Eigen::Vector3d::Zero();         // added to the camera-arm transform of the model
  Eigen::Vector3d model_error_turn_rad = Eigen::Vector3d::Zero();  // ... and its mount turned by this rotation vector
  // A camera-arm calibration C (CameraArmCalibration::correction()): the controller takes it out of
  // its camera model (correctedMount; a frame's own pose: C^-1 T_base_camera). Identity: none.
  Eigen::Isometry3d calibration = Eigen::Isometry3d::Identity();
  // False: T_base_camera from the robot model's mount and the pan-tilt's stamped state (the
  // simulation, a Dynamixel mount). True: the frame's own (a ROS camera's, from tf at its stamp);
  // a frame without a pose is then a fault.
  bool camera_pose_from_frame = false;
  std::uint64_t seed = 1;
};

// A frame kept for inspection (vsgrasp-viewer): at the object's detection,
// the gripper's first detection and the first loss of its track.
struct Snapshot {
  std::string name;  // "object_detected", "gripper_detected", "gripper_lost"
  RgbdFrame frame;   // T_base_camera is the model's (injected error included)
  double time_s = 0;
  std::optional<Eigen::Isometry3d> T_base_gripper;  // where the finger spaces E1/E2 were placed
  double opening_m = 0;                             // the commanded opening then
};

// The task's inputs as a trial loads them (configs/grasp.yaml, robot.yaml, perception.yaml,
// objects.yaml, the method profile applied), with no model error; real robots too.
// `object`: a name in objects.yaml; empty: its default_object.
GraspTaskInputs loadGraspTaskInputs(const std::string& config_dir, const std::string& profile,
                                    const std::string& object, GraspMethod method, std::uint64_t seed);
class GraspTask {
 public:
  // Loads nothing itself: the database comes in built (its weights are reset).
  GraspTask(GraspTaskInputs inputs, ReferenceDatabase db);
  ~GraspTask();
  std::function<void(const StepRecord&)> on_step;                         // every control step
  std::function<void(const std::string& name, const cv::Mat&)> on_image;  // key debug images
  std::function<void(const Snapshot&)> on_snapshot;                       // key frames
  // Never throws: any exception (a driver's, perception's, a callback's) ends the task as
  // Outcome::Error with the arm and the pan-tilt stopped; the error names its source
  // ("camera 'NAME': ...", "arm 'NAME': ...", "pan-tilt 'NAME': ...", "perception: ...", "task: ...",
  // "workspace: ..." for a pose the task itself refused when no other could be tried).
  // Every pose command is checked against config.workspace first (WorkspaceGuard: refused
  // ones count in GraspResult::workspace_violations). A frame the task cannot use
  // (frameFault: dropped, frozen, late, no depth) is skipped: no perception, no new
  // command, the arm goes on; none valid for config.watchdog_s and the arm and the
  // pan-tilt are stopped in that control step, which ends the task as Outcome::WatchdogStop.
  GraspResult run(RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt, GraspReferee& referee);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
