// The grasp task end to end on the simulated cell, its configuration, and
// its fault handling (a camera that stops, an arm command that fails).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/sim_trial.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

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

TEST(GraspPose, ApproachesPerpendicularToTheAxisFromTheBase) {
  const GraspConfig c = loadGraspConfig(kConfigs + "/grasp.yaml");
  GripperGeometry g;
  g.finger_length_m = 0.06;
  const Eigen::Isometry3d T = graspPose({0.6, 0.1, 0.1}, 0.04, 0.035, c, g);
  const Eigen::Vector3d a = Eigen::Vector3d(0.6, 0.1, 0).normalized();
  EXPECT_NEAR((-T.linear().col(2) - a).norm(), 0, 1e-9) << "fingers point from the base to the object";
  EXPECT_NEAR(T.linear().col(0).z(), 0, 1e-9) << "the opening is horizontal";
  EXPECT_NEAR(T.translation().z(), 0.04, 1e-9);
  // The axis sits radius + clearance along the fingers.
  EXPECT_NEAR((Eigen::Vector3d(0.6, 0.1, 0.04) - T.translation()).norm(), 0.035 + c.palm_clearance_m, 1e-9);
  EXPECT_ERROR_MENTIONS(graspPose({0, 0, 0.1}, 0.04, 0.035, c, g), "no approach direction");
}

TEST(GraspConfig, ErrorsNameTheField) {
  TempDir dir;
  std::ofstream(dir / "grasp.yaml") << "detection_timeout_s: -3\n";
  EXPECT_ERROR_MENTIONS(loadGraspConfig(dir / "grasp.yaml"), "detection_timeout_s");
  EXPECT_ERROR_MENTIONS(parseGraspMethod("magic"), "unknown grasp method");
  const GraspConfig c = loadGraspConfig(kConfigs + "/grasp.yaml");
  EXPECT_DOUBLE_EQ(c.lift_height_m, 0.15);
}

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

TEST(GraspTask, ADeadCameraEndsInAnErrorWithTheArmStopped) {
  SimTrialOptions o = trial(2, GraspMethod::VGG);
  o.camera_dies_after_s = 2.0;
  const SimTrialResult r = runSimTrial(o);
  EXPECT_EQ(r.result.outcome, Outcome::Error);
  EXPECT_NE(r.result.error.find("camera"), std::string::npos) << r.result.error;
  EXPECT_NE(r.result.error.find("stopped delivering"), std::string::npos) << r.result.error;
  EXPECT_LT(r.result.time_s, 2.5) << "no hang: it ends at the fault";
  EXPECT_TRUE(r.arm_stopped);
}

TEST(GraspTask, AFailingArmCommandEndsInAnError) {
  SimTrialOptions o = trial(2, GraspMethod::NVGG);
  o.arm_fails_after_s = 0.0;  // the first command after detection fails
  const SimTrialResult r = runSimTrial(o);
  EXPECT_EQ(r.result.outcome, Outcome::Error);
  EXPECT_NE(r.result.error.find("controller fault"), std::string::npos) << r.result.error;
  EXPECT_TRUE(r.arm_stopped);
}
