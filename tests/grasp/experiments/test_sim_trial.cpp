// The grasp task end to end on the simulated cell, and its fault handling
// (a camera that stops, an arm command that fails) through wrapped drivers.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>

#include "../../test_util.h"
#include "fault_drivers.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/experiments/sim_trial.h"
#include "vsgrasp/grasp/grasp_config.h"
#include "vsgrasp/sim/mujoco_world.h"
#include "vsgrasp/sim/sim_cell.h"

using namespace vsgrasp;
using vsgrasp::test::DyingCamera;
using vsgrasp::test::FailingArm;
using vsgrasp::test::RecordingArm;
using vsgrasp::test::TempDir;
using vsgrasp::test::WatchedPanTilt;

namespace {

SimTrialOptions trial(std::uint64_t seed, GraspMethod m) {
  SimTrialOptions o;
  o.seed = seed;
  o.method = m;
  o.config_dir = kConfigs;
  o.cache_dir = VSGRASP_TEST_CACHE_DIR;  // one database build shared by the tests
  return o;
}
}  // namespace

TEST(GraspTask, VisuallyGuidedTrialLiftsTheBottle) {
  SimTrialOptions o = trial(1, GraspMethod::VGG);
  int approach_steps = 0, with_fingers = 0;
  const SimTrialResult r = runSimTrial(o, [&](const StepRecord& s) {
    if (s.phase == Phase::Approach) ++approach_steps, with_fingers += s.fingers_seen > 0;
  });
  EXPECT_TRUE(isSuccess(r.result.outcome)) << toString(r.result.outcome) << " " << r.result.error;
  EXPECT_GT(r.result.detect_time_s, 0);
  EXPECT_LT(r.result.detect_time_s, 5);
  // The servo closes only once |target - gripper| is within grasp.yaml's servo.tolerance_m
  // (the profiles leave it); -1 would mean it never closed.
  const GraspConfig config = loadGraspConfig(kConfigs + "/grasp.yaml");
  EXPECT_GE(r.result.final_error_m, 0) << "closed";
  EXPECT_LE(r.result.final_error_m, config.tolerance_m);
  EXPECT_GT(with_fingers, approach_steps / 2) << "the fingers were tracked most of the approach";
  EXPECT_LT(r.true_final_error_m, 0.02) << "the real gripper ended up at the object";
}

// Contacts are sampled at the physics rate: a touch that begins and ends between two
// frames still counts as "touched" (once per frame, it was missed).
TEST(SimReferee, ATouchBetweenTwoFramesCounts) {
  SimTrialRig rig(trial(1, GraspMethod::VGG));
  MujocoWorld& w = rig.cell->world();
  mjModel* m = w.model();
  mjData* d = w.data();
  const std::string object = rig.inputs.object.name;
  const int joint = mj_name2id(m, mjOBJ_JOINT, object.c_str());
  ASSERT_GE(joint, 0);
  const int adr = m->jnt_qposadr[joint], vadr = m->jnt_dofadr[joint];
  const std::vector<double> rest(d->qpos + adr, d->qpos + adr + 7);
  rig.referee->onPhase(Phase::Approach);
  rig.referee->onFrame();
  ASSERT_FALSE(rig.referee->touchedBeforeClosing());
  // The object jumps into the left finger for 4 ms, then back where it stood, at rest.
  const Eigen::Vector3d finger = w.bodyPosition(w.bodyId("finger_left"));
  d->qpos[adr] = finger.x(), d->qpos[adr + 1] = finger.y(),
  d->qpos[adr + 2] = finger.z() - rig.inputs.object.height_m / 2;
  mj_forward(m, d);
  w.step(2);
  std::copy(rest.begin(), rest.end(), d->qpos + adr);
  std::fill(d->qvel + vadr, d->qvel + vadr + 6, 0.0);
  mj_forward(m, d);
  w.step(2);
  bool arm_touching_now = false;
  for (const int b : w.bodiesTouching(w.bodyId(object)))
    arm_touching_now = arm_touching_now || w.bodyRoot(b) == w.bodyRoot(w.bodyId("hand"));
  ASSERT_FALSE(arm_touching_now) << "the touch is over when the next frame comes";
  rig.referee->onFrame();
  EXPECT_TRUE(rig.referee->touchedBeforeClosing());
  EXPECT_FALSE(rig.referee->firstTouch().empty());
}

// Wrappers that outlive the trial; the decorator puts them between the simulation and the task.
struct Faults {
  std::unique_ptr<DyingCamera> camera;
  std::unique_ptr<FailingArm> arm;
  std::unique_ptr<WatchedPanTilt> pan_tilt;
  SimDriverDecorator decorator(double camera_dies_after_s, double arm_fails_after_s) {
    return [this, camera_dies_after_s, arm_fails_after_s](const SimDrivers& d, SimCell&) {
      camera = std::make_unique<DyingCamera>(*d.camera, camera_dies_after_s);
      arm = std::make_unique<FailingArm>(*d.arm, arm_fails_after_s);
      pan_tilt = std::make_unique<WatchedPanTilt>(*d.pan_tilt);
      return SimDrivers{camera.get(), arm.get(), pan_tilt.get()};
    };
  }
};

TEST(GraspTask, ADeadCameraEndsInAnErrorWithTheArmStopped) {
  SimTrialOptions o = trial(2, GraspMethod::VGG);
  Faults f;
  o.decorate_drivers = f.decorator(2.0, 1e9);
  const SimTrialResult r = runSimTrial(o);
  EXPECT_EQ(r.result.outcome, Outcome::Error);
  EXPECT_NE(r.result.error.find("camera"), std::string::npos) << r.result.error;
  EXPECT_NE(r.result.error.find("stopped delivering"), std::string::npos) << r.result.error;
  EXPECT_LT(r.result.time_s, 2.5) << "no hang: it ends at the fault";
  EXPECT_EQ(r.result.final_error_m, -1) << "it ended before closing";
  EXPECT_TRUE(f.arm->stopped());
  EXPECT_TRUE(f.pan_tilt->stopped());
}

TEST(GraspTask, AFailingArmCommandEndsInAnError) {
  SimTrialOptions o = trial(2, GraspMethod::NVGG);
  Faults f;
  o.decorate_drivers = f.decorator(1e9, 0.0);  // the first command after detection fails
  const SimTrialResult r = runSimTrial(o);
  EXPECT_EQ(r.result.outcome, Outcome::Error);
  EXPECT_NE(r.result.error.find("controller fault"), std::string::npos) << r.result.error;
  EXPECT_EQ(r.result.final_error_m, -1) << "it ended before closing";
  EXPECT_TRUE(f.arm->stopped());
  EXPECT_TRUE(f.pan_tilt->stopped());
}

// Faults of a SPEC (fault_injection.h) through runSimTrial: seeded from the trial's seed
// (the same run twice), the watchdog stopping the arm within one control period of its
// time when the camera delivers no depth for 1 s, and the run log saying so.
TEST(GraspTaskFaultInjection, ASpecIsReproducibleAndTheWatchdogStopsTheArmInTime) {
  SimTrialOptions o = trial(3, GraspMethod::VGG);
  o.faults = "nan=0.01:1";
  std::vector<SimTrialResult> results;
  for (int run = 0; run < 2; ++run) {
    RecordingArm* recorder = nullptr;
    std::unique_ptr<RecordingArm> arm;
    o.decorate_drivers = [&](const SimDrivers& d, SimCell&) {
      arm = std::make_unique<RecordingArm>(*d.arm);
      recorder = arm.get();
      return SimDrivers{d.camera, arm.get(), d.pan_tilt};
    };
    std::vector<StepRecord> steps;
    int stops_at_the_stop = -1;
    results.push_back(runSimTrial(o, [&](const StepRecord& s) {
      steps.push_back(s);
      if (s.watchdog_stop) stops_at_the_stop = recorder->stops;
    }));
    const SimTrialResult& r = results.back();
    EXPECT_EQ(r.faults, "nan=0.01:1");
    EXPECT_GT(r.faults_injected.no_depth, 0);
    ASSERT_EQ(r.result.outcome, Outcome::WatchdogStop) << toString(r.result.outcome) << " " << r.result.error;
    EXPECT_EQ(stops_at_the_stop, 1) << "the arm was stopped in the step that logged the stop";
    const double watchdog_s = loadGraspConfig(kConfigs + "/grasp.yaml").watchdog_s;
    const auto w = watchdogStopOf(steps, watchdog_s);
    ASSERT_TRUE(w);
    EXPECT_NEAR(w->period_s, 1 / 30.0, 1e-3);
    EXPECT_GE(w->latency_periods, -1e-6);
    EXPECT_LT(w->latency_periods, 1.0) << "within one control period";
    EXPECT_EQ(steps.back().frame_fault, "no depth");
  }
  EXPECT_EQ(results[0].result.time_s, results[1].result.time_s) << "the same seed, the same faults";
  EXPECT_EQ(results[0].faults_injected.no_depth, results[1].faults_injected.no_depth);
  EXPECT_EQ(results[0].result.invalid_frames, results[1].result.invalid_frames);
}

// A workspace that excludes the lift: the lift is refused before it reaches the arm and
// ends the trial as a fault naming the workspace; nothing outside the box was sent.
TEST(GraspTaskFaultInjection, APoseOutsideTheWorkspaceNeverReachesTheArm) {
  TempDir dir;
  std::filesystem::copy(kConfigs, dir.path(), std::filesystem::copy_options::recursive);
  std::string yaml;
  {
    std::ifstream in(dir / "grasp.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    yaml = ss.str();
  }
  const std::string was = yaml;
  yaml = std::regex_replace(yaml, std::regex("max_m: \\[1.00, 0.60, 0.70\\]"), "max_m: [1.00, 0.60, 0.15]");
  ASSERT_NE(yaml, was) << "grasp.yaml's workspace line changed: update this test";
  std::ofstream(dir / "grasp.yaml") << yaml;
  SimTrialOptions o = trial(1, GraspMethod::VGG);
  o.config_dir = dir.path().string();
  std::unique_ptr<RecordingArm> arm;
  o.decorate_drivers = [&](const SimDrivers& d, SimCell&) {
    arm = std::make_unique<RecordingArm>(*d.arm);
    return SimDrivers{d.camera, arm.get(), d.pan_tilt};
  };
  std::vector<StepRecord> steps;
  const SimTrialResult r = runSimTrial(o, [&](const StepRecord& s) { steps.push_back(s); });
  EXPECT_EQ(r.result.outcome, Outcome::Error);
  EXPECT_EQ(r.result.error.rfind("workspace: pose refused", 0), 0u) << r.result.error;
  EXPECT_GE(r.result.workspace_violations, 1);
  int refusals = 0;
  for (const StepRecord& s : steps) refusals += s.workspace_refusals;
  EXPECT_LE(refusals, r.result.workspace_violations) << "the last refusal ends the task before its step is logged";
  const GraspConfig c = loadGraspConfig(dir / "grasp.yaml");
  const Eigen::Vector3d centre = graspCentreInGripper(loadRobotModel(kConfigs + "/robot.yaml").gripper);
  ASSERT_FALSE(arm->poses.empty());
  for (const Eigen::Isometry3d& T : arm->poses)
    EXPECT_TRUE(c.workspace.contains(T * centre)) << "sent outside: " << (T * centre).transpose();
  EXPECT_GE(arm->stops, 1);
}
