// The grasp task's geometry and configuration, without the simulator.
#include <gtest/gtest.h>

#include <fstream>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/grasp_task.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {}  // namespace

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
