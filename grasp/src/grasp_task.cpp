#include "vsgrasp/grasp/grasp_task.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/drivers/pan_tilt_history.h"
#include "vsgrasp/drivers/stamped_history.h"
#include "vsgrasp/grasp/block_params.h"
#include "vsgrasp/grasp/blocks/object_localiser.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/method_profile.h"

namespace vsgrasp {

namespace {

// A fault with its source named: it ends the task as Outcome::Error.
class TaskFault : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "SOURCE: WHAT"; a WHAT that names the kind of device itself ("arm: ...") loses that prefix.
std::string withSource(const std::string& source, std::string what) {
  const std::string kind = source.substr(0, source.find(' ')) + ": ";
  if (what.rfind(kind, 0) == 0) what.erase(0, kind.size());
  return source + ": " + what;
}

// Inside a catch block: the exception in flight as a fault of `source`. (A pose the arm
// refuses is no fault: Impl::tryPose makes it a MoveResult before it gets here.)
[[noreturn]] void rethrowFrom(const std::string& source) {
  try {
    throw;
  } catch (const TaskFault&) {
    throw;
  } catch (const std::exception& e) {
    throw TaskFault(withSource(source, e.what()));
  } catch (...) {
    throw TaskFault(source + ": unknown exception");
  }
}

// Calls f; whatever it throws becomes a fault of `source`.
template <class F>
auto from(const std::string& source, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (...) {
    rethrowFrom(source);
  }
}

// "camera 'NAME'": a device as fault messages name it.
template <class Device>
std::string sourceName(const char* kind, const Device& d) {
  try {
    return std::string(kind) + " '" + d.name() + "'";
  } catch (...) {
    return kind;
  }
}

cv::Mat overlayMask(const cv::Mat& bgr, const cv::Mat& mask, const cv::Scalar& colour) {
  cv::Mat out = bgr.clone();
  out.setTo(colour, mask);
  return out;
}

}  // namespace

struct GraspTask::Impl {
  GraspTaskInputs in;
  PanTiltGeometry mount_model;  // the model the controller believes, injected error and calibration included
  int station = 0;              // pose commands so far: a calibration sample's station
  Eigen::Vector3d centre_G;
  bool vgg;
  // The blocks, each with its own parameters (block_params.h); the servo first: its law
  // decides whether the plan has stops along the approach.
  ObjectLocaliser localiser;
  VisualServo servo;
  ApproachPlan plan;
  GripperTrack track;
  CameraFocus focus;
  GraspSequencer seq;
  // One run: its drivers, callbacks and result.
  RgbdCamera* camera = nullptr;
  Arm* arm = nullptr;
  PanTilt* pan_tilt = nullptr;
  GraspReferee* referee = nullptr;
  const GraspTask* task = nullptr;
  std::string camera_src, arm_src, pan_tilt_src;  // "camera 'NAME'", ...: what faults are called
  PanTiltHistory mount_history;                   // the mount's pose at each frame's exposure
  ArmPoseHistory arm_history;                     // the arm's estimated pose, ditto (profile track.arm_pose)
  std::unique_ptr<WorkspaceGuard> guard;          // `arm` is this: every pose checked on its way
  GraspResult r;
  std::optional<double> t0;
  // The watchdog: the last valid frame (stamp, task time), the newest stamp seen (frames and
  // the mount's state), the frames not used since the last valid one, by kind.
  double last_valid_stamp = -1e300, last_valid_t = 0, now_stamp = -1e300;
  std::map<std::string, int> invalid_since;

  Impl(GraspTaskInputs i, ReferenceDatabase db)
      : in(std::move(i)),
        mount_model(correctedMount(withModelError(in.robot.pan_tilt, in.model_error_m, in.model_error_turn_rad),
                                   in.calibration)),
        centre_G(graspCentreInGripper(in.robot.gripper)),
        vgg(in.method == GraspMethod::VGG),
        localiser(in.detector, in.position_filter, in.object, std::move(db), in.seed),
        servo(makeVisualServo(in.config, vgg)),
        plan(approachPlanParams(in.config, servo.stopsAlongApproach()), in.robot.gripper),
        track(in.gripper, in.robot.gripper, gripperTrackParams(in.config)),
        focus(mount_model, cameraFocusParams(in.config)),
        seq(sequencerParams(in.config, vgg)) {}

  void begin(RgbdCamera& c, Arm& a, PanTilt& p, GraspReferee& ref, const GraspTask& t);
  bool step();  // one control step; true when the task has ended
  bool detect(const RgbdFrame& f, double t, StepRecord& rec);
  bool approach(const RgbdFrame& f, const ArmState& as, double t, StepRecord& rec);
  void execute(ServoCommand cmd, double t);
  void closeWhereTheArmIs(const ArmState& as, double t);
  // Commands a pose: the arm's refusal (out of reach, outside the workspace) is a value for
  // the blocks to act on; any other failure a fault.
  MoveResult tryPose(const Eigen::Isometry3d& pose);
  // Commands the current stop, with `correction` added first when given, else without it;
  // an unreachable stop is skipped (ApproachPlan::skip) until one is reached; the last one
  // refused is a fault.
  void commandStop(const Eigen::Vector3d* correction);
  bool closeAndLift(const ArmState& as, double t);
  bool skipFrame(const std::string& why, const ArmState& as, double t, StepRecord& rec);
  bool watchdogStop(const std::string& why, double t, StepRecord& rec);
  bool finish(Outcome o, double t);
  void fault(const std::string& what);
  void showObject(const RgbdFrame& f, double t);
  void showTrack(const RgbdFrame& f, const TrackOutput& o, double t, double opening_m);
};

GraspTask::GraspTask(GraspTaskInputs inputs, ReferenceDatabase db)
    : impl_(std::make_unique<Impl>(std::move(inputs), std::move(db))) {}
GraspTask::~GraspTask() = default;

void GraspTask::Impl::begin(RgbdCamera& c, Arm& a, PanTilt& p, GraspReferee& ref, const GraspTask& t) {
  guard = std::make_unique<WorkspaceGuard>(a, in.config.workspace, centre_G);
  camera = &c, arm = guard.get(), pan_tilt = &p, referee = &ref, task = &t;
  camera_src = sourceName("camera", c), arm_src = sourceName("arm", a), pan_tilt_src = sourceName("pan-tilt", p);
  mount_history.clear();
  arm_history.clear();
  station = 0;
  last_valid_stamp = -1e300, last_valid_t = 0, now_stamp = -1e300;
  invalid_since.clear();
  localiser.reset();  // every reference equally likely: a new task
  track.reset();
  servo.reset();
  seq.reset();
  r = GraspResult();
  t0.reset();
}

bool GraspTask::Impl::step() {
  RgbdFrame f;
  try {
    f = camera->grab();
  } catch (...) {
    rethrowFrom(camera_src);
  }
  const PanTiltState mount = from(pan_tilt_src, [&] {
    const PanTiltState s = pan_tilt->state();
    if (!s.fault.empty()) throw Error(s.fault);
    mount_history.add(s);
    return s;
  });
  // A frame the task cannot use (dropped, frozen, late, no depth) is timed by the clock that goes on.
  const std::string frame_fault = frameFault(f, last_valid_stamp, mount.stamp_s, in.config.frame_max_age_s);
  now_stamp = std::max({now_stamp, mount.stamp_s, f.stamp_s});
  const double stamp = frame_fault.empty() ? f.stamp_s : now_stamp;
  if (!t0) t0 = stamp;
  const double t = stamp - *t0;
  r.time_s = t;
  Eigen::Vector2d pt = mount.measured;
  if (frame_fault.empty()) {
    // The mount where it was when the frame was exposed (the frame's stamp), not now.
    pt = from(pan_tilt_src, [&] { return mount_history.at(f.stamp_s); });
    if (!in.camera_pose_from_frame) {
      f.T_base_camera = cameraPoseInBase(mount_model, pt.x(), pt.y());
      f.pose_known = true;
    } else if (!f.pose_known) {
      throw TaskFault(withSource(camera_src, "frame at " + std::to_string(f.stamp_s) + " s has no camera pose"));
    } else {
      f.T_base_camera = in.calibration.inverse() * f.T_base_camera;
    }
    last_valid_stamp = f.stamp_s, last_valid_t = t;
    invalid_since.clear();
  } else {
    ++r.invalid_frames;
    ++invalid_since[frame_fault];
  }
  referee->onFrame();
  const ArmState as = from(arm_src, [&] { return arm->state(); });
  if (!as.fault.empty()) throw TaskFault(withSource(arm_src, as.fault));
  from(arm_src, [&] { arm_history.add(as.stamp_s, as.estimated_pose); });
  StepRecord rec;
  rec.time_s = t;
  rec.phase = seq.phase();
  rec.pan_tilt_rad = pt;
  rec.commanded = as.commanded_pose * centre_G;
  rec.estimated = as.estimated_pose * centre_G;
  if (localiser.object()) rec.object = *localiser.object(), rec.object_reliable = true;
  rec.frame_fault = frame_fault;
  rec.last_valid_frame_s = last_valid_t;
  if (!frame_fault.empty()) return skipFrame(frame_fault, as, t, rec);
  const int refused0 = guard->refused();
  const auto perception0 = std::chrono::steady_clock::now();
  bool ended = false;
  switch (seq.phase()) {
    case Phase::Detect:
      ended = detect(f, t, rec);
      break;
    case Phase::Approach:
      ended = approach(f, as, t, rec);
      break;
    case Phase::Close:
    case Phase::Lift:
      ended = closeAndLift(as, t);
      break;
    case Phase::Done:
      return true;
  }
  if (ended) return true;
  if (seq.phase() == Phase::Detect) rec.perception_ms = msSince(perception0);
  rec.workspace_refusals = guard->refused() - refused0;
  if (task->on_step) task->on_step(rec);
  return false;
}

// A step without a usable frame: no perception and no new command (the arm goes on with
// the last one), the phases' clocks still run; no valid frame for watchdog_s stops the arm.
bool GraspTask::Impl::skipFrame(const std::string& why, const ArmState& as, double t, StepRecord& rec) {
  if (t - last_valid_t >= in.config.watchdog_s - 1e-9) return watchdogStop(why, t, rec);
  const int refused0 = guard->refused();
  switch (seq.phase()) {
    case Phase::Detect:
    case Phase::Approach:
      if (const auto o = seq.timedOut(t)) return finish(*o, t);
      if (seq.closeOnTimeout(t)) closeWhereTheArmIs(as, t);
      break;
    case Phase::Close:
    case Phase::Lift:  // the referee and the arm's state decide: no frame needed
      if (closeAndLift(as, t)) return true;
      break;
    case Phase::Done:
      return true;
  }
  rec.workspace_refusals = guard->refused() - refused0;
  if (task->on_step) task->on_step(rec);
  return false;
}

bool GraspTask::Impl::watchdogStop(const std::string& why, double t, StepRecord& rec) {
  from(arm_src, [&] { arm->stop(); });  // first: nothing below may delay it
  from(pan_tilt_src, [&] { pan_tilt->stop(); });
  std::string frames;
  for (const auto& [kind, n] : invalid_since) frames += (frames.empty() ? "" : ", ") + std::to_string(n) + " " + kind;
  char b[256];
  std::snprintf(b, sizeof b,
                "watchdog: no valid frame for %.3f s (the last at %.3f s; since then %s, this one %s); arm and "
                "pan-tilt stopped at %.3f s",
                t - last_valid_t, last_valid_t, frames.c_str(), why.c_str(), t);
  r.error = b;
  r.last_valid_frame_s = last_valid_t, r.watchdog_stop_s = t;
  rec.watchdog_stop = true;
  if (task->on_step) task->on_step(rec);  // the run log has the stop
  return finish(Outcome::WatchdogStop, t);
}

bool GraspTask::Impl::detect(const RgbdFrame& f, double t, StepRecord& rec) {
  const LocaliserOutput lo = from("perception", [&] { return localiser.step(f, t); });
  rec.detections = lo.detections;
  rec.rois = lo.rois;
  if (lo.estimate)
    rec.object = lo.estimate->position, rec.object_q = lo.estimate->q, rec.object_reliable = lo.reliable();
  if (!lo.reliable()) {
    if (const auto o = seq.timedOut(t)) return finish(*o, t);
    return false;
  }
  r.detect_time_s = localiser.detectTime_s();
  plan.plan(*localiser.object(), in.object);
  servo.reset();
  from(arm_src, [&] { arm->commandGripper(in.robot.gripper.max_opening_m); });
  commandStop(nullptr);  // near the base the farthest stops may be out of reach: start at the first reachable one
  track.start(plan.target(), f.stamp_s, t);
  seq.enter(Phase::Approach, t);
  referee->onPhase(Phase::Approach);
  showObject(f, t);
  return false;
}

bool GraspTask::Impl::approach(const RgbdFrame& f, const ArmState& as, double t, StepRecord& rec) {
  ServoInput si;
  // VGG pairs the frame with where the arm was at its exposure (a late frame shows the gripper
  // there), unless the profile reads the arm on arrival; NVGG has no frame of the gripper.
  const Eigen::Isometry3d at_frame =
      vgg && !in.config.arm_pose_on_arrival ? arm_history.at(f.stamp_s) : as.estimated_pose;
  si.nominal = at_frame * centre_G;
  si.gripper = si.nominal;  // NVGG: the controller's estimate is all there is
  Eigen::Vector3d look_at = si.nominal;
  if (vgg) {
    TrackInput ti;
    ti.t_s = t, ti.estimated_pose = at_frame, ti.opening_m = as.gripper_width_m;
    ti.debug_wanted = bool(task->on_image);
    const TrackOutput o = from("perception", [&] { return track.update(f, ti); });
    rec.fingers_seen = o.fingers_seen, rec.gripper_failure = o.failure;
    rec.gripper_cov = o.covariance, rec.perception_ms = o.perception_ms;
    si.gripper = o.position, si.confident = o.confident, si.seen = o.acquired, look_at = o.look_at;
    if (o.confident && !as.moving) {
      CameraArmObservation c;
      c.stamp_s = f.stamp_s, c.station = station;
      c.seen = in.calibration * o.position, c.seen_cov = o.covariance, c.arm = si.nominal;
      rec.calibration_sample = c;
    }
    if (o.event != TrackEvent::None) showTrack(f, o, t, as.gripper_width_m);
  }
  rec.gripper = si.gripper;
  si.target = plan.target(), si.last_stop = plan.last(), si.stop_pose = plan.current(),
  si.previous_stop_pose = plan.previous();
  si.across_axis = plan.acrossAxis(), si.across_tolerance_m = plan.acrossTolerance_m();
  rec.target = si.target;
  if (const auto pt = focus.step(look_at, f.T_base_camera))
    from(pan_tilt_src, [&] { pan_tilt->command(pt->x(), pt->y()); });
  if (const auto o = seq.timedOut(t)) return finish(*o, t);
  if (seq.closeOnTimeout(t)) return closeWhereTheArmIs(as, t), false;
  si.arm_moving = as.moving, si.commanded_pose = as.commanded_pose, si.t_s = t;
  const ServoCommand cmd = servo.step(si);
  rec.waiting = cmd.waiting;
  execute(cmd, t);
  return false;
}

void GraspTask::Impl::execute(ServoCommand cmd, double t) {
  switch (cmd.action) {
    case ServoAction::None:
      return;
    case ServoAction::Stop:
      from(arm_src, [&] { arm->stop(); });
      return;
    case ServoAction::MoveTo:  // the arm's answer goes back to the servo: taken, or a halved retry
      while (cmd.action == ServoAction::MoveTo) cmd = servo.answer(tryPose(cmd.pose));
      return;
    case ServoAction::NextStop:
      plan.advance();
      if (plan.last() && servo.leadsTheLastStop()) return;  // the servo's requests lead the arm there
      commandStop(&cmd.correction);                         // as at the start, with the correction learnt so far
      return;
    case ServoAction::Close:
      r.final_error_m = cmd.error_m;
      from(arm_src, [&] { arm->commandGripper(std::max(0.0, in.object.diameter_m - in.config.close_margin_m)); });
      seq.enter(Phase::Close, t);
      referee->onPhase(Phase::Close);
      return;
  }
}

// NVGG past the arrival timeout: no track to say where the gripper is, so it closes
// where the arm is (stopped first), as when the servo says Close.
void GraspTask::Impl::closeWhereTheArmIs(const ArmState& as, double t) {
  from(arm_src, [&] { arm->stop(); });
  ServoCommand close;
  close.action = ServoAction::Close;
  close.error_m = (plan.target() - as.estimated_pose * centre_G).norm();
  execute(close, t);
}

MoveResult GraspTask::Impl::tryPose(const Eigen::Isometry3d& pose) {
  try {
    arm->commandPose(pose);
    ++station;
    return MoveResult::taken();
  } catch (const OutsideWorkspace& e) {
    return MoveResult::refused(std::string("workspace: ") + e.what());
  } catch (const OutOfReach& e) {
    return MoveResult::refused(withSource(arm_src, e.what()));
  } catch (...) {
    rethrowFrom(arm_src);
  }
}

void GraspTask::Impl::commandStop(const Eigen::Vector3d* correction) {
  for (;;) {
    if (correction) {
      Eigen::Isometry3d corrected = plan.current();
      corrected.translation() += *correction;
      if (tryPose(corrected).accepted) return;
    }
    const MoveResult stop = tryPose(plan.current());
    if (stop.accepted) return;
    if (!plan.skip()) throw TaskFault(stop.refusal);  // no other pose to try
  }
}

bool GraspTask::Impl::closeAndLift(const ArmState& as, double t) {
  if (!seq.verdictDue(t, as.moving)) return false;
  RefereeVerdict v;
  v.knocked_over = referee->objectKnockedOver();
  v.held_by_both_fingers = referee->heldByBothFingers();
  v.touched_before_closing = referee->touchedBeforeClosing();
  v.rise_m = referee->objectRise_m();
  v.lifted = referee->objectLifted(in.config.lift_success_height_m);
  const SequencerDecision d = seq.decide(v, as.commanded_pose, t);
  if (d.outcome) return finish(*d.outcome, t);
  if (d.lift_to) {
    const MoveResult lift = tryPose(*d.lift_to);
    if (!lift.accepted) throw TaskFault(lift.refusal);
    referee->onPhase(Phase::Lift);
  }
  return false;
}

bool GraspTask::Impl::finish(Outcome o, double t) {
  r.outcome = o;
  r.time_s = t;
  r.corrections = servo.corrections(), r.waits = servo.waits(), r.unreachable = servo.unreachable();
  if (guard) r.workspace_violations = guard->refused();
  seq.enter(Phase::Done, t);
  referee->onPhase(Phase::Done);
  return true;
}

void GraspTask::Impl::fault(const std::string& what) {
  try {
    arm->stop();
  } catch (...) {
  }
  try {
    pan_tilt->stop();
  } catch (...) {
  }
  r.error = what;
  try {
    finish(Outcome::Error, r.time_s);
  } catch (...) {  // the referee's onPhase: the fault is already the outcome
  }
}

void GraspTask::Impl::showObject(const RgbdFrame& f, double t) {
  if (task->on_image) {
    cv::Mat img = f.color.clone();
    const Eigen::Vector3d in_cam = f.T_base_camera.inverse() * *localiser.object();
    if (in_cam.z() > 0) {
      const Eigen::Vector2d uv = f.intrinsics.project(in_cam);
      cv::circle(img, cv::Point(int(uv.x()), int(uv.y())), 8, cv::Scalar(0, 0, 255), 2);
    }
    task->on_image("object_detected", img);
  }
  if (task->on_snapshot) task->on_snapshot({"object_detected", f, t, std::nullopt, 0.0});
}

// Debug images of the finger spaces at the first detection and the first loss of the track.
void GraspTask::Impl::showTrack(const RgbdFrame& f, const TrackOutput& o, double t, double opening_m) {
  const bool found = o.event == TrackEvent::FirstDetection;
  const std::string prefix = found ? "gripper_finger" : "gripper_lost_finger";
  for (int i = 0; i < 2; ++i) {
    const FingerSpaceDebug& d = o.debug.fingers[i];
    const std::string n = prefix + std::to_string(i + 1) + "_";
    cv::Mat proj = f.color.clone();
    cv::rectangle(proj, d.rectangle, cv::Scalar(0, 255, 255), 1);
    task->on_image(n + "a_projection", overlayMask(proj, d.in_projection, cv::Scalar(255, 0, 255)));
    task->on_image(n + "b_colour_match", overlayMask(f.color, d.colour_match, cv::Scalar(0, 255, 0)));
    task->on_image(n + "c_space_check", d.space_check);
    task->on_image(n + "d_filtered", d.filtered);
  }
  if (task->on_snapshot) task->on_snapshot({found ? "gripper_detected" : "gripper_lost", f, t, o.believed, opening_m});
}

GraspResult GraspTask::run(RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt, GraspReferee& referee) {
  Impl& m = *impl_;
  try {
    m.begin(camera, arm, pan_tilt, referee, *this);
    referee.onPhase(Phase::Detect);
    while (!m.step()) {
    }
  } catch (const TaskFault& e) {  // a device's, or a refused pose with no other to try
    m.fault(e.what());
  } catch (const std::exception& e) {  // planning, the referee, a callback
    m.fault(withSource("task", e.what()));
  } catch (...) {
    m.fault("task: unknown exception");
  }
  return m.r;
}

GraspTaskInputs loadGraspTaskInputs(const std::string& config_dir, const std::string& profile_name,
                                    const std::string& object, GraspMethod method, std::uint64_t seed) {
  const std::string cfg_dir = config_dir.empty() ? defaultConfigDir() : config_dir;
  const ObjectCatalog objects = loadObjectCatalog(cfg_dir + "/objects.yaml");
  GraspTaskInputs in;
  in.object = objects.find(objects.nameOr(object));  // empty: objects.yaml default_object
  in.config = loadGraspConfig(cfg_dir + "/grasp.yaml");
  in.robot = loadRobotModel(cfg_dir + "/robot.yaml");
  const MethodProfile profile = loadMethodProfile(profile_name, cfg_dir);
  applyMethodProfile(profile, in.config, in.robot);
  const ConfigNode perception = perceptionConfig(cfg_dir, profile);
  in.detector = loadDetectorParams(perception);
  in.position_filter = loadPositionFilterParams(perception);
  in.gripper = loadGripperTrackerParams(perception);
  in.method = method;
  in.seed = seed;
  return in;
}

}  // namespace vsgrasp
