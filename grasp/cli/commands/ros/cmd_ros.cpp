// `vsgrasp ros`: the grasp task as a ROS 1 node. The camera, the arm, the
// pan-tilt and the referee are topics (configs/ros.yaml, drivers/ros); the task
// is the same GraspTask `vsgrasp grasp` runs on the simulation. It publishes
// markers for RViz, the task's state each control step and the outcome.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "command_registry.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/drivers/clock_mapped_pan_tilt.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/dynamixel/servo_bus_simulator.h"
#include "vsgrasp/grasp/grasp_task.h"
#include "vsgrasp/grasp/method_profile.h"
#include "vsgrasp/grasp/run_record.h"
#include "vsgrasp/perception/finger_space_filter.h"
#include "vsgrasp/perception/gripper_tracker.h"
#include "vsgrasp/ros/ros_bridge.h"
#include "vsgrasp/ros/ros_robot_side.h"  // steadyNow_s
#if VSGRASP_WITH_SIM
#include "sim_options.h"
#include "vsgrasp/experiments/sim_trial.h"
#endif

namespace fs = std::filesystem;

namespace vsgrasp::cli {
namespace {

struct RosOptions : CommonOptions {
  std::string ros_config;  // empty: config_dir/ros.yaml
  std::string method = "vgg";
  std::string profile = kDefaultProfile;
  std::string database;         // a database file (vsgrasp db build)
  bool sim_database = false;    // the simulated trials' database (cached)
  std::string world = "harsh";  // ... of this world's sim.yaml
  std::uint64_t seed = 1;
  double model_error_mm = 0;
  double master_timeout_s = 2.0;
  std::string out;  // run record folder; empty: none
  bool quiet = false;
  bool simulated_bus = false;                 // pan_tilt.driver dynamixel: a simulated servo bus on a pseudo-terminal
  std::string calibration, save_calibration;  // camera-arm calibration files to start from, to write
};

// --calibration FILE / --save-calibration FILE: the online camera-arm calibration of this run
// (grasp/blocks/camera_arm_calibration.h); none without either.
std::optional<CameraArmCalibration> openCalibration(const RosOptions& o, GraspTaskInputs& in) {
  if (o.calibration.empty() && o.save_calibration.empty()) return std::nullopt;
  if (!o.save_calibration.empty()) {
    const fs::path dir = fs::absolute(o.save_calibration).parent_path();
    if (!fs::is_directory(dir)) throw Error("--save-calibration " + o.save_calibration + ": no folder " + dir.string());
  }
  std::optional<CameraArmCalibration> c;
  c.emplace(loadCalibrationParams(o.config_dir), in.robot.pan_tilt.pan_axis_in_base);
  if (!o.calibration.empty()) {
    try {
      c->startFrom(loadCalibration(o.calibration));
    } catch (const Error& e) {
      throw Error(std::string(e.what()).rfind(o.calibration, 0) == 0 ? e.what() : o.calibration + ": " + e.what());
    }
  }
  in.calibration = c->correction();
  if (!o.calibration.empty())
    std::printf("calibration: %s %s (std at the workspace %.1f mm, trust_std_m %.1f mm)\n", o.calibration.c_str(),
                c->trusted() ? "used" : "not used", 1000 * c->estimate()->workspaceStd_m(),
                1000 * c->params().trust_std_m);
  return c;
}

// The referee's answers from the referee topic; none received by the verdict is an error.
class TopicReferee : public GraspReferee {
 public:
  TopicReferee(RosBridge& b, std::string topic) : b_(b), topic_(std::move(topic)) {}
  // The task's phase as it changes (mid-step): what the state message tells the robot's referee.
  void onPhase(Phase p) override { phase_ = p; }
  Phase phase() const { return phase_; }
  bool touchedBeforeClosing() const override { return get().touched_before_closing; }
  bool objectKnockedOver() const override { return get().knocked_over; }
  bool heldByBothFingers() const override { return get().held_by_both_fingers; }
  double objectRise_m() const override { return get().object_rise_m; }

 private:
  RosRefereeState get() const {
    const RosRefereeState s = b_.referee();
    if (!s.received)
      throw Error("referee: nothing on " + topic_ + " by the verdict (a grasp_referee status is needed)");
    return s;
  }
  RosBridge& b_;
  std::string topic_;
  Phase phase_ = Phase::Detect;
};

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

RosMarker sphere(const std::string& ns, const Eigen::Vector3d& p, double d, Eigen::Vector4f rgba) {
  RosMarker m;
  m.ns = ns;
  m.shape = RosMarker::Shape::Sphere;
  m.pose.translation() = p;
  m.scale = Eigen::Vector3d::Constant(d);
  m.rgba = rgba;
  return m;
}

// Markers of one step: the object's estimate (a cylinder of its size), the target, the
// gripper's estimate (a sphere of its 2-sigma size) and the controller's own estimate.
std::vector<RosMarker> stepMarkers(const StepRecord& s, const ObjectSpec& object) {
  std::vector<RosMarker> out;
  if (s.object) {
    RosMarker m;
    m.ns = "object";
    m.shape = RosMarker::Shape::Cylinder;
    m.pose.translation() = *s.object + Eigen::Vector3d(0, 0, object.height_m / 2);
    m.scale = Eigen::Vector3d(object.diameter_m, object.diameter_m, object.height_m);
    m.rgba = s.object_reliable ? Eigen::Vector4f(0.1f, 0.8f, 0.1f, 0.6f) : Eigen::Vector4f(0.9f, 0.7f, 0.1f, 0.4f);
    out.push_back(m);
  }
  if (s.target) out.push_back(sphere("target", *s.target, 0.015, {1, 0, 0, 0.9f}));
  if (s.gripper) {
    const double sigma = std::sqrt(std::max(0.0, s.gripper_cov.trace() / 3));
    out.push_back(sphere("gripper_estimate", *s.gripper, std::max(0.01, 4 * sigma), {0.1f, 0.4f, 1, 0.6f}));
  }
  out.push_back(sphere("gripper_nominal", s.estimated, 0.01, {0.6f, 0.6f, 0.6f, 0.8f}));
  // This frame's ROIs (Detect): cylinders along their axis estimate, short-lived (a frame's worth).
  for (std::size_t i = 0; i < s.rois.size(); ++i) {
    const RoiInBase& r = s.rois[i];
    RosMarker m;
    m.ns = "rois";
    m.id = int(i);
    m.shape = RosMarker::Shape::Cylinder;
    m.pose.translation() = r.centroid;
    m.pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), r.axis).toRotationMatrix();
    m.scale = Eigen::Vector3d(r.width_m, r.width_m, r.height_m);
    m.rgba = r.matched ? Eigen::Vector4f(0.2f, 0.9f, 0.9f, 0.5f) : Eigen::Vector4f(0.9f, 0.9f, 0.9f, 0.3f);
    m.lifetime_s = 0.2;
    out.push_back(m);
  }
  return out;
}

// E1 and E2 (the finger spaces, with the tracker's margin epsilon) where a key frame placed them.
std::vector<RosMarker> fingerSpaceMarkers(const Snapshot& s, const GripperGeometry& g, double margin_m) {
  std::vector<RosMarker> out;
  if (!s.T_base_gripper) return out;
  FingerGeometry fg = fingerGeometry(g, s.opening_m);
  fg.max_error_m = margin_m;
  for (int i = 1; i <= 2; ++i) {
    const FingerSpace e = fingerSpace(fg, i);
    RosMarker m;
    m.ns = "finger_spaces";
    m.id = i;
    m.shape = RosMarker::Shape::Cube;
    m.pose = *s.T_base_gripper;
    m.pose.translation() = *s.T_base_gripper * ((e.min + e.max) / 2);
    m.scale = e.max - e.min;
    m.rgba = {1, 0, 1, 0.3f};
    out.push_back(m);
  }
  return out;
}

ReferenceDatabase loadDatabase(const RosOptions& o) {
#if VSGRASP_WITH_SIM
  if (o.sim_database) {
    SimTrialOptions t;
    t.object = o.object, t.world = o.world, t.config_dir = o.config_dir, t.profile = o.profile;
    worldFile(o.config_dir, o.world);
    return simulatedTrialDatabase(t);
  }
#else
  if (o.sim_database) throw Error("vsgrasp ros: --sim-database needs the simulation (built with VSGRASP_WITH_SIM=OFF)");
#endif
  return ReferenceDatabase::load(o.database);
}

// pan_tilt.driver dynamixel: the mount on its serial bus (or a simulated one), configured and
// activated (a dead bus fails here, naming the port and the servo).
struct DynamixelMount {
  std::optional<dynamixel::ServoBusSimulator> bus;
  std::unique_ptr<dynamixel::DynamixelPanTilt> driver;
};
void openMount(const RosBridgeConfig& rc, const RosOptions& o, const std::string& ros_config, DynamixelMount& m) {
  if (o.simulated_bus && rc.pan_tilt.driver != "dynamixel")
    throw Error("vsgrasp ros: --simulated-bus is for pan_tilt.driver: dynamixel (" + ros_config + " has " +
                rc.pan_tilt.driver + ")");
  if (rc.pan_tilt.driver != "dynamixel") return;
  dynamixel::DynamixelPanTiltConfig dc = dynamixel::loadDynamixelPanTiltConfig(rc.pan_tilt.dynamixel_config);
  if (o.simulated_bus) {
    dynamixel::ServoBusSimulatorOptions bo;
    bo.baud_bps = dc.baud_bps;
    m.bus.emplace(std::vector<dynamixel::SimulatedServo>{{std::uint8_t(dc.pan.id)}, {std::uint8_t(dc.tilt.id)}}, bo);
    dc.port = m.bus->port();
  }
  m.driver = std::make_unique<dynamixel::DynamixelPanTilt>(dc);
  m.driver->configure();
  m.driver->activate();
}

// The task's callbacks: each step's markers, state (the lockstep's answer) and progress line;
// debug images; E1/E2 at the key frames.
void connectOutputs(GraspTask& task, RosBridge& bridge, const TopicReferee& referee, const GraspTaskInputs& in,
                    const RosOptions& o, RunRecordWriter& record) {
  task.on_step = [&bridge, &referee, &in, &o, &record](const StepRecord& s) {
    const std::string phase = lower(toString(referee.phase()));  // after the step (s.phase: at its start)
    bridge.publishMarkers(stepMarkers(s, in.object));
    RosTaskState st;
    st.stamp_s = bridge.lastFrameStamp_s();
    st.phase = phase;
    st.commands = bridge.commandsPublished();
    st.step_ms = 1000 * (steadyNow_s() - bridge.lastGrabWall_s());
    bridge.publishState(st);
    if (!o.out.empty()) record.addStep(s);
    if (!o.quiet)
      std::printf("[%7.2f s] %-8s%s%s\n", s.time_s, phase.c_str(), s.object_reliable ? " object reliable" : "",
                  s.gripper ? (" gripper seen by " + std::to_string(s.fingers_seen) + " finger(s)").c_str() : "");
  };
  task.on_image = [&bridge, &o, &record](const std::string& name, const cv::Mat& img) {
    bridge.publishImage(name, img, bridge.lastFrameStamp_s());
    if (!o.out.empty()) record.addImage(name, img);
  };
  task.on_snapshot = [&bridge, &in](const Snapshot& s) {
    bridge.publishMarkers(fingerSpaceMarkers(s, in.robot.gripper, in.robot.gripper.max_error_m));
  };
}

// The end: the last state and the latched outcome on their topics, the run record.
int finishRos(const GraspResult& r, RosBridge& bridge, const RosOptions& o, RunRecordWriter& record) {
  const std::string outcome = r.outcome == Outcome::Error ? "error: " + r.error : toString(r.outcome);
  RosTaskState st;
  st.stamp_s = bridge.lastFrameStamp_s();
  st.phase = "done";
  st.outcome = r.outcome == Outcome::Error ? "error" : toString(r.outcome);
  st.message = r.error;
  st.commands = bridge.commandsPublished();
  bridge.publishState(st);
  bridge.publishOutcome(outcome);
  bridge.spinFor(0.3);  // let the latched outcome and the last commands go out
  if (!o.out.empty()) {
    RunSummary sum;
    sum.outcome = r.outcome;
    sum.time_s = r.time_s;
    sum.detect_time_s = r.detect_time_s;
    sum.final_error_mm = 1000 * r.final_error_m;
    sum.corrections = r.corrections;
    sum.waits = r.waits;
    sum.error = r.error;
    record.setSummary(sum);
    record.save(o.out);
  }
  std::printf("outcome: %s after %.2f s; %d corrections, %d waits\n", outcome.c_str(), r.time_s, r.corrections,
              r.waits);
  if (r.outcome == Outcome::Error) {
    std::fprintf(stderr, "vsgrasp ros: %s\n", r.error.c_str());
    return 1;
  }
  return isSuccess(r.outcome) ? 0 : 4;
}

int runRos(const RosOptions& o) {
  const std::string ros_config = o.ros_config.empty() ? o.config_dir + "/ros.yaml" : o.ros_config;
  const RosBridgeConfig rc = loadRosBridgeConfig(ros_config);
  const GraspMethod method = parseGraspMethod(o.method);
  loadMethodProfile(o.profile, o.config_dir);  // an unknown profile fails before any work
  loadObjectCatalog(o.config_dir + "/objects.yaml").find(o.object);
  if (o.database.empty() == !o.sim_database)
    throw Error("vsgrasp ros: give one of --database FILE (vsgrasp db build) or --sim-database");
  if (!o.out.empty()) checkRunFolderWritable(o.out);
  GraspTaskInputs in = loadGraspTaskInputs(o.config_dir, o.profile, o.object, method, o.seed);
  ReferenceDatabase db = loadDatabase(o);
  in.camera_pose_from_frame = true;  // tf's base -> camera at each frame's stamp
  // The robot's model of its mount (its pointing): a simulated trial's miscalibration, as ros-sim's tf has it.
  in.model_error_m = trialModelError(o.model_error_mm / 1000, o.seed);
  std::optional<CameraArmCalibration> calib = openCalibration(o, in);
  DynamixelMount mount;
  openMount(rc, o, ros_config, mount);
  RosBridge bridge(rc, o.master_timeout_s);
  // The Dynamixel driver stamps replies on the steady clock; frames carry ROS time.
  std::optional<ClockMappedPanTilt> mount_on_frame_clock;
  if (mount.driver)
    mount_on_frame_clock.emplace(*mount.driver, [&bridge] { return bridge.rosNow_s() - steadyNow_s(); });
  PanTilt& pan_tilt = mount.driver ? static_cast<PanTilt&>(*mount_on_frame_clock) : bridge.panTilt();
  TopicReferee referee(bridge, rc.referee_topic);
  RunMetadata meta;
  meta.object = o.object;
  meta.method = method;
  meta.seed = o.seed;
  meta.profile = o.profile;
  meta.world = "ros";
  meta.config_dir = fs::absolute(o.config_dir).string();
  RunRecordWriter record(meta);
  GraspTask task(in, std::move(db));
  connectOutputs(task, bridge, referee, in, o, record);
  if (calib && !o.save_calibration.empty())
    task.on_step = [inner = task.on_step, &calib](const StepRecord& s) {
      inner(s);
      if (s.calibration_sample) calib->add(*s.calibration_sample);
    };
  std::printf("ros: %s, %s, profile %s, camera %s, arm %s, pan-tilt %s\n", o.object.c_str(), toString(method),
              o.profile.c_str(), bridge.camera().name().c_str(), bridge.arm().name().c_str(), pan_tilt.name().c_str());
  std::fflush(stdout);
  const GraspResult r = task.run(bridge.camera(), bridge.arm(), pan_tilt, referee);
  if (mount.driver) mount.driver->deactivate();  // torque off
  if (calib && !o.save_calibration.empty() && r.outcome != Outcome::Error) {
    std::printf("%s\n", calib->endRun().message.c_str());
    if (calib->estimate()) saveCalibration(o.save_calibration, *calib->estimate());
    std::printf("calibration: wrote %s\n", o.save_calibration.c_str());
  }
  return finishRos(r, bridge, o, record);
}

}  // namespace

const CommandRegistration kRosCommand{
    {"ros",
     "The grasp task as a ROS 1 node: camera, arm, pan-tilt and referee on topics "
     "(configs/ros.yaml); markers, state and outcome published",
     kConfigDir | kObject},
    [](CLI::App& app_cmd) -> CommonOptions* {
      auto* cmd = &app_cmd;
      auto o = std::make_shared<RosOptions>();
      cmd->add_option("--ros-config", o->ros_config,
                      "the bridge's topics, frames and timeouts (default CONFIG_DIR/ros.yaml)");
      addMethodOption(*cmd, o->method);
      cmd->add_option("--profile", o->profile, kProfileHelp)->capture_default_str();
      cmd->add_option("--database", o->database, "reference database file (vsgrasp db build)");
      cmd->add_flag("--sim-database", o->sim_database, "the simulated trials' database (for `vsgrasp ros-sim`)");
#if VSGRASP_WITH_SIM
      cmd->add_option("--world", o->world, std::string(kWorldHelp) + " (only which database --sim-database builds)")
          ->capture_default_str();
#endif
      cmd->add_option("--seed", o->seed, "the task's seed (perception's random draws)")->capture_default_str();
      addModelErrorOption(*cmd, o->model_error_mm,
                          "mm: the mount model's error of simulated trial --seed (what `ros-sim --model-error` puts "
                          "into tf, so the pan-tilt is pointed with the same wrong model); 0 on a real robot");
      cmd->add_option("--master-timeout", o->master_timeout_s, "s, wait for the ROS master")
          ->check(CLI::Range(0.0, 60.0))
          ->capture_default_str();
      cmd->add_option("--out", o->out,
                      "write the run record here (run.json, result.json, run_log.jsonl, debug images)");
      cmd->add_flag("--quiet", o->quiet, "no progress lines");
      cmd->add_option(
          "--calibration", o->calibration,
          "camera-arm calibration file to start from (vsgrasp session, --save-calibration): the model takes "
          "it out once its std is below calibration.yaml trust_std_m");
      cmd->add_option("--save-calibration", o->save_calibration,
                      "learn the camera-arm calibration from this run's gripper observations (VGG) and write it here");
      cmd->add_flag("--simulated-bus", o->simulated_bus,
                    "pan_tilt.driver dynamixel: drive a simulated servo bus on a pseudo-terminal instead of the port");
      cmd->callback([o] {
        const int rc = runRos(*o);
        if (rc != 0) throw CLI::RuntimeError(rc);
      });
      return o.get();
    }};

}  // namespace vsgrasp::cli
