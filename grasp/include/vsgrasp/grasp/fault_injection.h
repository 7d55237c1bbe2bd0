#pragma once
// Fault injection through the driver interfaces (issue 18): wrappers of any
// RgbdCamera, Arm and PanTilt that lose, freeze, delay or blank frames, stall the
// mount, and make the arm stop short or move late, as a SPEC string says. They sit
// between the drivers and the task (the simulated trial puts them there:
// SimTrialOptions::faults, `vsgrasp grasp/trials --faults SPEC`, grasp.yaml `faults`),
// so no driver carries fault code and the same wrappers fit over real devices.
//
// SPEC: items NAME=V[:V...] separated by commas (spaces ignored); "" or "none": no
// faults. A NAME given twice is an error, as is an unknown NAME, a value out of its
// range or too many values. P is a probability in [0, 1] per event: each frame for
// the camera's faults, each command for the mount's and the arm's. Times are seconds
// of the frame clock (RgbdFrame::stamp_s, the states' stamp_s). A camera fault that
// starts lasts D s: every frame exposed within D s of the first is affected (D = 0:
// that one frame).
//   drop=P[:D]            frames lost: the period passes without one (grab() returns an
//                         empty frame stamped when it was due, see RgbdCamera::grab). D: 0.
//   freeze=P[:D]          the camera repeats its last frame, same image and stamp. D: 1 s.
//   late=P[:L[:D]]        frames arrive L s late (default 0.5 s): the frame exposed L s ago
//                         (or the oldest kept, at the start) with its own stamp. D: 0.
//   nan=P[:D]             no depth: the whole depth image NaN (odd episodes) or 0 (even). D: 0.
//   nan_patch=P[:R[:D]]   depth NaN over the gripper: within R m (default 0.06) of its grasp
//                         centre, a disc as the frame's camera sees it. D: 0.
//   pan_tilt_stall=P[:D]  a mount command starts, with probability P, a stall of D s
//                         (default 2 s): the mount stops where it is and takes no command;
//                         its state reports the last request as commanded, which is carried
//                         out when the stall ends.
//   arm_short=P[:F]       a pose command stops short: the arm is sent the pose F (default
//                         0.5, in (0, 1)) of the way from its previous command (position
//                         linearly, rotation by slerp); its state reports the requested pose
//                         as commanded.
//   arm_late=P[:D]        a pose command reaches the arm D s late (default 0.5 s); meanwhile
//                         the arm carries on with its previous command and its state reports
//                         the request as commanded. A newer command replaces a pending one.
//   camera_dies=T         T s after its first frame, grab() throws as a camera whose device
//                         stopped (a fault: the task ends in "error").
//   arm_fails=T           T s after the arm is first used, its commands are rejected as by a
//                         controller fault (the task ends in "error").
// Each fault draws one number per event from its own generator, seeded from the trial
// seed and the fault's name, whether or not it is active: the same seed and SPEC give
// the same faults, and adding a fault to a SPEC leaves the others' draws unchanged.
//
// Whether a frame is valid (the task's watchdog, GraspTask) is the controller's
// business, not this file's: the wrappers only misbehave; frameFault() below is the
// check the task applies.
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"
#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

struct StepRecord;

// A fault that starts with probability p per event and lasts duration_s.
struct FaultEpisode {
  double p = 0;
  double duration_s = 0;
  bool on() const { return p > 0; }
};

struct FaultSpec {
  FaultEpisode drop, freeze{0, 1.0}, late, nan, nan_patch;
  double late_by_s = 0.5;            // late: how late (s)
  double nan_patch_radius_m = 0.06;  // nan_patch: around the grasp centre (m)
  FaultEpisode pan_tilt_stall{0, 2.0};
  double arm_short_p = 0, arm_short_fraction = 0.5;
  double arm_late_p = 0, arm_late_s = 0.5;
  double camera_dies_s = -1, arm_fails_s = -1;  // < 0: never
  bool empty() const;
};

// Throws vsgrasp::Error naming the item and what is wrong with it (the grammar above).
FaultSpec parseFaultSpec(const std::string& spec);
// The canonical SPEC: the faults that are on, in the order above, every value written
// ("" when none); parseFaultSpec(toString(s)) gives s back.
std::string toString(const FaultSpec& s);

// What the wrappers did (counts of events).
struct FaultCounts {
  int frames = 0, dropped = 0, frozen = 0, late = 0, no_depth = 0, patched = 0;
  int mount_commands = 0, mount_stalls = 0, mount_commands_held = 0;
  int arm_commands = 0, arm_short = 0, arm_late = 0, arm_late_refused = 0;
  FaultCounts& operator+=(const FaultCounts& o);
};

// The same generator on every platform (std::uniform_real_distribution is not).
class FaultDraws {
 public:
  FaultDraws(std::uint64_t seed, const std::string& fault);
  double uniform();  // [0, 1)

 private:
  std::mt19937_64 rng_;
};

// An episode of a fault: drawn once per event; active from a draw below p for duration_s.
class EpisodeState {
 public:
  EpisodeState(const FaultEpisode& e, std::uint64_t seed, const std::string& fault) : e_(e), draws_(seed, fault) {}
  // One event at `now_s`: true when the fault is on for it. `started` tells a new episode.
  bool step(double now_s, bool* started = nullptr);
  int episodes() const { return episodes_; }

 private:
  FaultEpisode e_;
  FaultDraws draws_;
  double until_s_ = -1e300;
  int episodes_ = 0;
};

// Where the gripper's grasp centre is (base frame), for nan_patch; empty: unknown.
using GripperLocator = std::function<std::optional<Eigen::Vector3d>()>;

class FaultyCamera : public RgbdCamera {
 public:
  // `gripper` is asked only when nan_patch is on (empty: no patch is drawn).
  FaultyCamera(RgbdCamera& inner, const FaultSpec& spec, std::uint64_t seed, GripperLocator gripper = {});
  // Always grabs the inner camera's next frame (its clock goes on), then misbehaves.
  RgbdFrame grab() override;
  std::string name() const override { return inner_.name(); }
  const FaultCounts& counts() const { return counts_; }

 private:
  RgbdCamera& inner_;
  FaultSpec spec_;
  GripperLocator gripper_;
  EpisodeState drop_, freeze_, late_, nan_, patch_;
  std::deque<RgbdFrame> history_;  // late: the frames of the last late_by_s
  std::optional<RgbdFrame> last_;  // freeze: the last frame delivered
  std::optional<double> first_stamp_;
  FaultCounts counts_;
};

class FaultyPanTilt : public PanTilt {
 public:
  FaultyPanTilt(PanTilt& inner, const FaultSpec& spec, std::uint64_t seed);
  std::string name() const override { return inner_.name(); }
  void command(double pan_rad, double tilt_rad) override;
  void stop() override;
  PanTiltState state() const override;  // carries out a held request once its stall is over
  const FaultCounts& counts() const { return counts_; }

 private:
  PanTilt& inner_;
  EpisodeState stall_;
  double duration_s_;
  mutable std::optional<Eigen::Vector2d> held_;  // the request a stall holds back
  double stall_until_s_ = -1e300;
  mutable FaultCounts counts_;
};

class FaultyArm : public Arm {
 public:
  FaultyArm(Arm& inner, const FaultSpec& spec, std::uint64_t seed);
  std::string name() const override { return inner_.name(); }
  int joints() const override { return inner_.joints(); }
  void commandJoints(const JointVector& q) override;
  void commandPose(const Eigen::Isometry3d& T_base_gripper) override;
  void commandGripper(double opening_m) override;
  void stop() override;
  ArmState state() const override;  // sends a late command once it is due
  const FaultCounts& counts() const { return counts_; }

 private:
  double now() const;  // the inner arm's clock; the first call starts arm_fails' time
  void checkFailed() const;
  void deliver() const;
  Arm& inner_;
  FaultSpec spec_;
  FaultDraws short_draws_, late_draws_;
  mutable std::optional<Eigen::Isometry3d> pending_;  // arm_late: the request not yet sent
  mutable double due_s_ = 0;
  mutable std::optional<Eigen::Isometry3d> requested_;  // what the state reports as commanded
  mutable std::optional<double> first_s_;
  mutable FaultCounts counts_;
};

// The three wrappers over one robot, for one trial. The gripper locator defaults to the
// inner arm's estimated pose (the gripper basis origin).
class FaultInjector {
 public:
  FaultInjector(const FaultSpec& spec, std::uint64_t seed, RgbdCamera& camera, Arm& arm, PanTilt& pan_tilt,
                GripperLocator gripper = {});
  RgbdCamera& camera() { return camera_; }
  Arm& arm() { return arm_; }
  PanTilt& panTilt() { return pan_tilt_; }
  FaultCounts counts() const;

 private:
  FaultyCamera camera_;
  FaultyArm arm_;
  FaultyPanTilt pan_tilt_;
};

// ---- The controller's side -------------------------------------------------

// A pose outside the workspace, refused before it reached the arm. An OutOfReach, so the
// task's callers try another pose (a smaller correction, the next stop) as for one out of
// reach.
class OutsideWorkspace : public OutOfReach {
 public:
  using OutOfReach::OutOfReach;
};

// The arm as the task commands it: a pose whose grasp centre (T * centre_in_gripper) is
// not in `box` (NaN included) throws OutsideWorkspace and is counted, without reaching
// `inner`; everything else passes through. (Joint commands pass unchecked: the task sends none.)
class WorkspaceGuard : public Arm {
 public:
  WorkspaceGuard(Arm& inner, const WorkspaceBox& box, const Eigen::Vector3d& centre_in_gripper)
      : inner_(inner), box_(box), centre_(centre_in_gripper) {}
  std::string name() const override { return inner_.name(); }
  int joints() const override { return inner_.joints(); }
  void commandJoints(const JointVector& q) override { inner_.commandJoints(q); }
  void commandPose(const Eigen::Isometry3d& T_base_gripper) override;
  void commandGripper(double opening_m) override { inner_.commandGripper(opening_m); }
  void stop() override { inner_.stop(); }
  ArmState state() const override { return inner_.state(); }
  int refused() const { return refused_; }

 private:
  Arm& inner_;
  WorkspaceBox box_;
  Eigen::Vector3d centre_;
  int refused_ = 0;
};

// Why the task cannot use a frame, or "" when it can (GraspTask's watchdog):
//   "dropped"   no images (RgbdCamera::grab's empty frame: the period passed without one)
//   "frozen"    the stamp of the last valid frame again
//   "late"      older than the last valid frame, or than `pan_tilt_stamp_s` by more than max_age_s
//   "no depth"  no depth pixel finite and > 0
// `last_valid_stamp_s` < -1e299: none yet.
std::string frameFault(const RgbdFrame& f, double last_valid_stamp_s, double pan_tilt_stamp_s, double max_age_s);

// ---- Reading a run's log ---------------------------------------------------

// The watchdog's stop in a run log (StepRecord::watchdog_stop): when the last valid
// frame was, when the stop was commanded, and that latency past the deadline
// (last valid + watchdog_s) in control periods (the median interval between steps).
struct WatchdogStop {
  double last_valid_s = 0, stop_s = 0, period_s = 0;
  double latency_s = 0;        // stop - (last valid + watchdog_s)
  double latency_periods = 0;  // latency_s / period_s
};
std::optional<WatchdogStop> watchdogStopOf(const std::vector<StepRecord>& steps, double watchdog_s);
// Steps whose commanded grasp centre (StepRecord::commanded, what the arm reports) lies
// outside the workspace: commands that reached the arm although they should not have.
int stepsCommandedOutside(const std::vector<StepRecord>& steps, const WorkspaceBox& box);

}  // namespace vsgrasp
