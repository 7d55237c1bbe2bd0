#pragma once
// The grasp task of the paper's experiments: detect the object, estimate its
// position until reliable, approach perpendicular to its axis, close, lift.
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
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/perception/object_detector.h"

namespace vsgrasp {

struct GraspConfig {
  double detection_timeout_s = 30, arrival_timeout_s = 30;
  double pre_grasp_distance_m = 0.12, pre_grasp_height_m = 0.08, palm_clearance_m = 0.012, grasp_height_fraction = 0.40;
  double gain = 0.8, tolerance_m = 0.008, waypoint_tolerance_m = 0.02, max_uncertainty_m = 0.015;
  int settle_frames = 4;
  double max_correction_m = 0.06;
  int max_corrections = 12;
  double close_margin_m = 0.01, close_time_s = 1.0;
  double lift_height_m = 0.15, lift_success_height_m = 0.10, lift_hold_s = 1.0;
  bool camera_focus = true;
  double camera_deadband_rad = 0.05;
};
GraspConfig loadGraspConfig(const std::string& grasp_yaml);  // throws naming file and field

enum class GraspMethod { NVGG, VGG };
const char* toString(GraspMethod m);
GraspMethod parseGraspMethod(const std::string& s);  // "vgg" | "nvgg"

// The paper's six outcomes, plus "error" (a fault: dead camera, failed arm command).
enum class Outcome { ObjectNotDetected, GripperLost, GraspingFailed, LiftingFailed, ObjectTouched, ObjectNotTouched, Error };
const char* toString(Outcome o);  // "object not detected", ...
Outcome parseOutcome(const std::string& s);  // inverse of toString; throws vsgrasp::Error on an unknown name
bool isSuccess(Outcome o);        // the object was lifted
constexpr int kOutcomes = 7;

enum class Phase { Detect, Approach, Close, Lift, Done };
const char* toString(Phase p);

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
  virtual double objectRise_m() const = 0;      // since the start of the trial
};

// One control step, for the run log and the progress display.
struct StepRecord {
  double time_s = 0;
  Phase phase = Phase::Detect;
  std::optional<Eigen::Vector3d> object;  // base frame (the model's)
  double object_q = 0;
  bool object_reliable = false;
  int detections = 0;
  std::optional<Eigen::Vector3d> gripper;  // Kalman (VGG) or controller (NVGG) grasp centre
  Eigen::Matrix3d gripper_cov = Eigen::Matrix3d::Zero();
  int fingers_seen = 0;
  std::string gripper_failure;
  Eigen::Vector3d commanded = Eigen::Vector3d::Zero();  // grasp centre as requested from the arm
  std::optional<Eigen::Vector3d> target;                // where the grasp centre should go
  bool waiting = false;                                 // stopped on uncertainty
  double perception_ms = 0;
};

struct GraspResult {
  Outcome outcome = Outcome::Error;
  std::string error;  // for Outcome::Error
  double time_s = 0, detect_time_s = -1;
  double final_error_m = -1;  // |target - visual (or nominal) gripper| at closing
  int corrections = 0, waits = 0;
  int unreachable = 0;  // correction requests the arm refused as out of reach
};

struct GraspTaskInputs {
  GraspConfig config;
  RobotModel robot;
  ObjectSpec object;
  DetectorParams detector;
  PositionFilterParams position_filter;
  GripperTrackerParams gripper;
  GraspMethod method = GraspMethod::VGG;
  Eigen::Vector3d model_error_m = Eigen::Vector3d::Zero();  // added to the camera-arm transform of the model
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

class GraspTask {
 public:
  // Loads nothing itself: the database comes in built (its weights are reset).
  GraspTask(GraspTaskInputs inputs, ReferenceDatabase db);
  ~GraspTask();
  std::function<void(const StepRecord&)> on_step;                      // every control step
  std::function<void(const std::string& name, const cv::Mat&)> on_image;  // key debug images
  std::function<void(const Snapshot&)> on_snapshot;                     // key frames
  // Never throws on driver faults: they end the task as Outcome::Error with the arm stopped.
  GraspResult run(RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt, GraspReferee& referee);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The grasp orientation: approach horizontal, from the arm's base towards the
// object, perpendicular to its (vertical) axis; x_G horizontal across.
// The object's axis lies (radius + palm clearance) along the fingers, at most f_l - 1 cm.
Eigen::Isometry3d graspPose(const Eigen::Vector3d& object_axis_point, double grasp_centre_height_m, double radius_m,
                            const GraspConfig& c, const GripperGeometry& g);

}  // namespace vsgrasp
