// The grasp task end to end on the simulated cell, and its fault handling
// (a camera that stops, an arm command that fails) through wrapped drivers.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <memory>

#include "../test_util.h"
#include "fault_drivers.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/sim/sim_trial.h"

using namespace vsgrasp;
using vsgrasp::test::DyingCamera;
using vsgrasp::test::FailingArm;
using vsgrasp::test::WatchedPanTilt;

namespace {
const std::string kConfigs = VSGRASP_CONFIG_DIR;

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
  EXPECT_GE(r.result.final_error_m, 0);
  EXPECT_LT(r.result.final_error_m, 0.01);
  EXPECT_GT(with_fingers, approach_steps / 2) << "the fingers were tracked most of the approach";
  EXPECT_LT(r.true_final_error_m, 0.02) << "the real gripper ended up at the object";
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
  EXPECT_TRUE(f.arm->stopped());
  EXPECT_TRUE(f.pan_tilt->stopped());
}
