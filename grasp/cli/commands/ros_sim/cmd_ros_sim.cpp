// `vsgrasp ros-sim`: the simulated robot of a trial (SimTrialRig: the same
// placement, arm error and model error as `vsgrasp grasp --seed N`) as a ROS 1
// node on configs/ros.yaml's topics, for `vsgrasp ros` to drive: rendered
// camera frames and tf (the model's camera pose, injected error included, as
// a miscalibrated robot's tf would be), arm and pan-tilt joint states, the
// controller's gripper estimate and motion status, the referee (the
// simulation's judge); pose, gripper, stop and pan-tilt commands are obeyed.
//
// Lockstep (default): after each frame the simulation waits for the bridge's
// state message of that frame and for every command it counted, so a run
// over ROS steps exactly as a direct run does. --camera-dies-at shuts the
// camera's publishers down at that simulated time and then runs in real time,
// timing how long after the last frame the arm's stop command arrives.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "command_registry.h"
#include "sim_options.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/drivers/pan_tilt_history.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/ros/ros_robot_side.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_cell.h"

namespace vsgrasp::cli {
namespace {

struct RosSimOptions : CommonOptions {
  std::string ros_config;
  std::string world = "harsh";
  std::string profile = kDefaultProfile;
  double model_error_mm = 40;
  std::uint64_t seed = 1;
  int distractors = 0;
  bool free_running = false;       // no lockstep: the simulation in real time
  double camera_dies_at_s = -1;    // simulated s; < 0: never
  double camera_info_delay_s = 0;  // simulated s after the first frame before camera_info is published
  bool no_camera_info = false;
  double answer_timeout_s = 10;  // lockstep: wait this long (wall) for the bridge's answer to a frame
  double connect_timeout_s = 10;
  double max_time_s = 60;  // simulated
  double master_timeout_s = 2;
  bool quiet = false;
};

Phase phaseNamed(const std::string& s) {
  for (Phase p : {Phase::Detect, Phase::Approach, Phase::Close, Phase::Lift, Phase::Done}) {
    std::string n = toString(p);
    for (char& c : n) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (n == s) return p;
  }
  throw Error("ros-sim: the bridge's state names an unknown phase '" + s + "'");
}

// The simulated drivers obey the bridge's commands (inside side.spin()).
void obeyCommands(RosRobotSide& side, SimTrialRig& rig) {
  side.on_pose = [&rig](const Eigen::Isometry3d& T) -> std::string {
    try {
      rig.arm->commandPose(T);
      return "ok";
    } catch (const OutOfReach& e) {
      return std::string("out_of_reach: ") + e.what();
    } catch (const std::exception& e) {
      return std::string("error: ") + e.what();
    }
  };
  side.on_gripper = [&rig](double w) { rig.arm->commandGripper(w); };
  side.on_stop = [&rig] { rig.arm->stop(); };
  side.on_pan_tilt = [&rig](double p, double q) { rig.pan_tilt->command(p, q); };
}

// The camera's tf at a frame's exposure, from the mount then (as the task pairs them).
Eigen::Isometry3d cameraTfAt(PanTiltHistory& seen, const PanTiltState& now, const PanTiltGeometry& mount,
                             double stamp_s) {
  seen.add(now);
  const Eigen::Vector2d pt = seen.at(stamp_s);
  return cameraPoseInBase(mount, pt.x(), pt.y());
}

// The clock, arm, mount and referee, stamped now (the frame keeps its exposure's stamp:
// with the world's camera latency it is older).
PanTiltState publishStates(RosRobotSide& side, SimTrialRig& rig, double stamp_s) {
  side.publishClock(stamp_s);
  rig.referee->onFrame();
  const ArmState as = rig.arm->state();
  const PanTiltState ps = rig.pan_tilt->state();
  RosArmReport a;
  a.stamp_s = stamp_s;
  a.joints = as.measured;
  a.joint_velocities.assign(as.measured.size(), 0.0);
  a.estimated_pose = as.estimated_pose;
  a.moving = as.moving;
  side.publishArm(a);
  side.publishPanTilt(stamp_s, ps.measured.x(), ps.measured.y());
  RosRefereeState r;
  r.received = true;
  r.stamp_s = stamp_s;
  r.touched_before_closing = rig.referee->touchedBeforeClosing();
  r.knocked_over = rig.referee->objectKnockedOver();
  r.held_by_both_fingers = rig.referee->heldByBothFingers();
  r.object_rise_m = rig.referee->objectRise_m();
  side.publishReferee(r);
  return ps;
}

// Lockstep: wait for the bridge's state of this frame and every command it counted,
// resending a frame lost on the way (a connection still being made; the bridge ignores
// a stamp it has already handled).
void awaitAnswer(RosRobotSide& side, const RgbdFrame& f, const Eigen::Isometry3d& T_cam, double sent_wall,
                 double timeout_s) {
  double resent_wall = sent_wall;
  for (;;) {
    side.spin(0.0005);
    const auto st = side.lastState();
    if (st && st->stamp_s >= f.stamp_s - 1e-9 && side.commandsReceived() >= st->commands) return;
    if (side.outcome()) return;
    if (steadyNow_s() - resent_wall > 0.5) side.publishFrame(f, T_cam), resent_wall = steadyNow_s();
    if (steadyNow_s() - sent_wall > timeout_s)
      throw Error("ros-sim: `vsgrasp ros` did not answer the frame at " + std::to_string(f.stamp_s) + " s within " +
                  std::to_string(timeout_s) + " s");
  }
}

// Wait for `vsgrasp ros` to subscribe (frames sent before are lost); 0: do not wait.
void awaitBridge(RosRobotSide& side, double timeout_s) {
  const double c0 = steadyNow_s();
  while (timeout_s > 0 && !side.bridgeConnected()) {
    if (steadyNow_s() - c0 > timeout_s)
      throw Error("ros-sim: no `vsgrasp ros` connected within " + std::to_string(timeout_s) + " s");
    side.spin(0.05);
  }
}

void printTimes(const char* what, std::vector<double> ms) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  std::printf("ros-sim: %s median %.2f ms, p90 %.2f ms, max %.2f ms over %zu frames\n", what, ms[ms.size() / 2],
              ms[ms.size() * 9 / 10], ms.back(), ms.size());
}

int runRosSim(const RosSimOptions& o) {
  const RosBridgeConfig rc = loadRosBridgeConfig(o.ros_config.empty() ? o.config_dir + "/ros.yaml" : o.ros_config);
  worldFile(o.config_dir, o.world);
  SimTrialOptions t;
  t.object = o.object, t.world = o.world, t.profile = o.profile, t.config_dir = o.config_dir;
  t.model_error_m = o.model_error_mm / 1000, t.seed = o.seed, t.distractors = o.distractors;
  SimTrialRig rig(t, false);  // the world's camera latency; compute is paced here (lockstep or real time)
  if (int(rc.arm.joint_names.size()) != rig.arm->joints())
    throw Error("ros-sim: " + std::to_string(rc.arm.joint_names.size()) +
                " arm.joint_names in the ROS config, the simulated arm has " + std::to_string(rig.arm->joints()));
  const PanTiltGeometry mount = withModelError(rig.inputs.robot.pan_tilt, rig.inputs.model_error_m);
  RosRobotSide side(rc, rc.node_name + "_sim_robot", o.master_timeout_s);
  side.setCameraInfoDelay(o.no_camera_info ? std::numeric_limits<double>::infinity() : o.camera_info_delay_s);
  obeyCommands(side, rig);
  awaitBridge(side, o.connect_timeout_s);
  if (!o.quiet)
    std::printf("ros-sim: %s in the %s world, seed %llu, model error %.0f mm; publishing\n", o.object.c_str(),
                o.world.c_str(), (unsigned long long)o.seed, o.model_error_mm);
  std::fflush(stdout);
  Phase phase = Phase::Detect;
  bool lockstep = !o.free_running;
  double last_frame_wall = -1, camera_died_wall = -1;
  std::vector<double> answer_ms;  // lockstep: frame published -> the bridge's state for it (wall)
  std::vector<double> added_ms;   // ... minus the task's own time on the step: the bridge's (transport, conversion, tf)
  const int physics_steps = std::max(1, int(std::lround(1.0 / (rig.sim.rate_hz * rig.cell->world().timestep()))));
  double last_frame_stamp = 0, stop_stamp = -1;
  PanTiltHistory mount_seen;
  for (;;) {
    const double step_wall0 = steadyNow_s();
    // Advance the simulation by one frame period; once the camera is dead, without rendering
    // (the physics alone keeps up with real time on a loaded machine).
    RgbdFrame f;
    if (camera_died_wall < 0) {
      f = rig.camera->grab();
    } else {
      rig.cell->world().step(physics_steps);
      f.stamp_s = rig.cell->world().time();
    }
    const PanTiltState ps = publishStates(side, rig, rig.cell->world().time());
    const bool camera_dead = o.camera_dies_at_s >= 0 && f.stamp_s >= o.camera_dies_at_s;
    if (camera_dead && camera_died_wall < 0) {
      side.stopCamera();
      camera_died_wall = steadyNow_s();
      lockstep = false;
      if (!o.quiet) std::printf("ros-sim: camera stopped at %.3f s (simulated)\n", f.stamp_s);
    }
    const Eigen::Isometry3d T_cam = cameraTfAt(mount_seen, ps, mount, f.stamp_s);
    if (!camera_dead) side.publishFrame(f, T_cam), last_frame_wall = steadyNow_s(), last_frame_stamp = f.stamp_s;
    if (lockstep) {
      awaitAnswer(side, f, T_cam, last_frame_wall, o.answer_timeout_s);
      answer_ms.push_back(1000 * (steadyNow_s() - last_frame_wall));
      if (const auto st = side.lastState(); st && !side.outcome()) added_ms.push_back(answer_ms.back() - st->step_ms);
    } else {
      side.spin(std::max(0.0, 1.0 / rig.sim.rate_hz - (steadyNow_s() - step_wall0)));  // real time
    }
    if (const auto st = side.lastState()) {
      const Phase p = phaseNamed(st->phase);
      if (p != phase) rig.referee->onPhase(p), phase = p;
    }
    if (camera_died_wall >= 0 && side.lastStopWall_s() >= camera_died_wall) {
      stop_stamp = f.stamp_s;  // the stop arrived during this frame period (simulated time)
      break;
    }
    if (side.outcome()) break;
    if (f.stamp_s > o.max_time_s)
      throw Error("ros-sim: no outcome after " + std::to_string(o.max_time_s) + " s simulated");
  }
  if (camera_died_wall >= 0) {
    std::printf("ros-sim: arm stop command %.3f s (simulated) after the camera's last frame; %.3f s wall\n",
                stop_stamp >= 0 ? stop_stamp - last_frame_stamp : -1.0, side.lastStopWall_s() - last_frame_wall);
    side.spin(0.3);
  }
  if (!answer_ms.empty()) std::printf("ros-sim: %zu frames in lockstep\n", answer_ms.size());
  printTimes("frame -> the bridge's answer", answer_ms);
  printTimes("added latency (frame published -> its commands and state received, minus the task's step)", added_ms);
  std::printf("ros-sim: outcome on %s: %s\n", rc.outcome_topic.c_str(),
              side.outcome() ? side.outcome()->c_str() : "(none)");
  return side.outcome() ? 0 : 1;
}

}  // namespace

const CommandRegistration kRosSimCommand{
    {"ros-sim",
     "The simulated robot of a trial as a ROS 1 node on configs/ros.yaml's topics, "
     "for `vsgrasp ros` (lockstep: the same steps as `vsgrasp grasp`)",
     kConfigDir | kObject},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<RosSimOptions>();
      cmd->add_option("--ros-config", o->ros_config, "topics, frames and timeouts (default CONFIG_DIR/ros.yaml)");
      cmd->add_option("--world", o->world, kWorldHelp)->capture_default_str();
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      addModelErrorOption(*cmd, o->model_error_mm, "mm, random vector added to the camera-arm transform (into tf)");
      cmd->add_option("--seed", o->seed, "trial seed: placement, arm error, model error")->capture_default_str();
      cmd->add_option("--distractors", o->distractors, "other objects of the set on the table")->capture_default_str();
      cmd->add_flag("--free-running", o->free_running, "no lockstep: the simulation runs in real time");
      cmd->add_option("--camera-dies-at", o->camera_dies_at_s, "simulated s: shut the camera's publishers down then")
          ->check(CLI::Range(0.0, 600.0));
      cmd->add_option(
             "--camera-info-delay", o->camera_info_delay_s,
             "simulated s after the first frame before camera_info is published (a driver whose CameraInfo is late)")
          ->check(CLI::Range(0.0, 600.0))
          ->capture_default_str();
      cmd->add_flag("--no-camera-info", o->no_camera_info, "publish no camera_info at all (a cloud topic without one)");
      cmd->add_option("--answer-timeout", o->answer_timeout_s,
                      "s (wall), lockstep: wait for the bridge's answer to a frame")
          ->check(CLI::Range(0.01, 600.0))
          ->capture_default_str();
      cmd->add_option(
             "--connect-timeout", o->connect_timeout_s,
             "s (wall), wait for `vsgrasp ros` to connect (0: do not wait, e.g. for `vsgrasp segment ros:TOPIC`)")
          ->check(CLI::Range(0.0, 600.0))
          ->capture_default_str();
      cmd->add_option("--max-time", o->max_time_s, "simulated s without an outcome: an error")
          ->check(CLI::Range(1.0, 3600.0))
          ->capture_default_str();
      cmd->add_option("--master-timeout", o->master_timeout_s, "s, wait for the ROS master")
          ->check(CLI::Range(0.0, 60.0))
          ->capture_default_str();
      cmd->add_flag("--quiet", o->quiet, "no progress lines");
      cmd->callback([o] {
        const int rc = runRosSim(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
