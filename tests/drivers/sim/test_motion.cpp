// The simulated arm's and pan-tilt's motion, the camera mount model and the
// injected model error; off-centre grasps.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../../test_util.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/camera_mount.h"
#include "vsgrasp/sim/sim_cell.h"

using namespace vsgrasp;
using vsgrasp::test::sideGrasp;

namespace {

SimCell motionCell(std::uint64_t seed) {
  return SimCell(loadSimConfig(kConfigs), loadObjectCatalog(kConfigs + "/objects.yaml"), seed);
}

ArmErrorParams exact() {
  ArmErrorParams e;
  e.sigma_m = e.drift_step_m = 0;
  return e;
}

Eigen::Vector3d bodyPos(SimCell& cell, const std::string& name) {
  const double* p = cell.world().data()->xpos + 3 * cell.world().bodyId(name);
  return {p[0], p[1], p[2]};
}
}  // namespace

TEST(CameraMount, NominalModelMatchesTheSimulatedMount) {
  SimCell cell = motionCell(1);
  const RobotModel robot = loadRobotModel(kConfigs + "/robot.yaml");
  const int cam = cell.world().cameraId("rgbd");
  for (const auto& [pan, tilt] :
       std::vector<std::pair<double, double>>{{0, 0}, {0.3, 0.85}, {-0.7, 1.1}, {1.2, -0.3}}) {
    cell.setPanTilt(pan, tilt);
    const Eigen::Isometry3d sim = cell.world().cameraPose(cam);
    const Eigen::Isometry3d model = cameraPoseInBase(robot.pan_tilt, pan, tilt);
    EXPECT_LT((sim.translation() - model.translation()).norm(), 1e-6) << pan << ", " << tilt;
    EXPECT_LT((sim.linear() - model.linear()).norm(), 1e-6) << pan << ", " << tilt;
  }
}

TEST(CameraMount, LookingAtPutsTheTargetOnTheOpticalAxis) {
  const RobotModel robot = loadRobotModel(kConfigs + "/robot.yaml");
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.55, 0.0, 0.0), Eigen::Vector3d(0.45, -0.2, 0.25), Eigen::Vector3d(0.7, 0.15, -0.05)}) {
    const Eigen::Vector2d pt = panTiltLookingAt(robot.pan_tilt, p);
    const Eigen::Vector3d in_cam = cameraPoseInBase(robot.pan_tilt, pt.x(), pt.y()).inverse() * p;
    EXPECT_GT(in_cam.z(), 0.3);
    EXPECT_LT(std::hypot(in_cam.x(), in_cam.y()) / in_cam.z(), 1e-3) << p.transpose();  // < 0.06 degrees
  }
}

TEST(CameraMount, ModelErrorHasTheRequestedLengthAndMovesOnlyTheModel) {
  std::mt19937_64 rng(3);
  const Eigen::Vector3d a = randomModelError(0.04, rng), b = randomModelError(0.04, rng);
  EXPECT_NEAR(a.norm(), 0.04, 1e-12);
  EXPECT_GT((a - b).norm(), 1e-3) << "a fresh direction per trial";
  const RobotModel robot = loadRobotModel(kConfigs + "/robot.yaml");
  const Eigen::Isometry3d T0 = cameraPoseInBase(robot.pan_tilt, 0.2, 0.8);
  const Eigen::Isometry3d T1 = cameraPoseInBase(withModelError(robot.pan_tilt, a), 0.2, 0.8);
  EXPECT_NEAR((T1.translation() - T0.translation() - a).norm(), 0, 1e-12);
  EXPECT_LT((T1.linear() - T0.linear()).norm(), 1e-12);
}

TEST(SimArm, GravityCompensationRemovesTheSagAndJointsRespectTheSpeedLimit) {
  SimCell cell = motionCell(2);
  cell.placeObject("water_bottle");
  SimConfig cfg = loadSimConfig(kConfigs);
  SimArm arm(cell.world(), exact(), cfg.arm_motion);
  arm.reset(cfg.arm_home_rad);
  const Eigen::Isometry3d T = sideGrasp({0.45, -0.1, 0.2});
  arm.commandPose(T);
  const JointVector start = arm.state().measured;
  cell.world().step(100);  // 0.2 s
  const JointVector mid = arm.state().measured;
  for (int i = 0; i < kArmJoints; ++i)
    EXPECT_LE(std::abs(mid[i] - start[i]), cfg.arm_motion.max_joint_speed_rad_s * 0.2 + 0.01) << "joint " << i + 1;
  EXPECT_TRUE(arm.state().moving);
  for (int k = 0; k < 100 && arm.state().moving; ++k) cell.world().step(100);
  EXPECT_FALSE(arm.state().moving);
  EXPECT_LT((arm.truePose().translation() - T.translation()).norm(), 0.003) << "sag with gravity compensation";
  // Without compensation the links sag under gravity: the compensation is what removes it.
  ArmMotionParams no_comp = cfg.arm_motion;
  no_comp.gravity_compensation = false;
  SimCell cell2 = motionCell(2);
  SimArm sagging(cell2.world(), exact(), no_comp);
  sagging.reset(cfg.arm_home_rad);
  sagging.commandPose(T);
  cell2.world().step(5000);
  EXPECT_GT((sagging.truePose().translation() - T.translation()).norm(), 0.004);
}

namespace {
// The gripper's path (one point per camera frame at 30 Hz) on a move from the home pose to
// `T`, with (resend) or without the same goal re-sent, 2 mm apart, every other frame early on.
std::vector<Eigen::Vector3d> pathTo(const Eigen::Isometry3d& T, bool resend) {
  SimCell cell = motionCell(2);
  SimConfig cfg = loadSimConfig(kConfigs);
  SimArm arm(cell.world(), exact(), cfg.arm_motion);
  arm.reset(cfg.arm_home_rad);
  arm.commandPose(T);
  std::vector<Eigen::Vector3d> path;
  for (int k = 0; k < 400 && arm.state().moving; ++k) {
    cell.world().step(17);
    path.push_back(arm.truePose().translation());
    if (resend && k % 2 == 0 && k < 60) {
      Eigen::Isometry3d again = T;
      again.translation().y() += (k % 4 == 0 ? 0.002 : -0.002);
      arm.commandPose(again);
    }
  }
  EXPECT_FALSE(arm.state().moving);
  return path;
}
}  // namespace

TEST(SimArm, RequestsMidMoveKeepTheGripperOnItsPath) {
  // The paper's servo corrects the request while the arm moves: the same goal, a few mm
  // apart, arrives every few frames. Each must go on from where the arm's set-point is,
  // so the gripper keeps to the path of the single move; re-planned from the old goal's
  // end, the set-point swoops from here to there in joint space, far off that path.
  const Eigen::Isometry3d T = sideGrasp({0.49, 0.02, 0.16});
  const std::vector<Eigen::Vector3d> alone = pathTo(T, false), resent = pathTo(T, true);
  double worst_m = 0;
  for (const Eigen::Vector3d& p : resent) {
    double nearest = 1e9;
    for (const Eigen::Vector3d& q : alone) nearest = std::min(nearest, (p - q).norm());
    worst_m = std::max(worst_m, nearest);
  }
  EXPECT_LT(worst_m, 0.01) << "off the single move's path by " << 1000 * worst_m << " mm";
}

TEST(SimPanTilt, MovesAtItsSpeedLimitAndStaysInItsRange) {
  SimCell cell = motionCell(1);
  SimPanTilt pt(cell.world(), 1.0);
  const Eigen::Vector2d start = pt.measured();
  pt.command(start.x() + 0.8, start.y());
  cell.world().step(200);  // 0.4 s at 1 rad/s
  EXPECT_LT(pt.measured().x() - start.x(), 0.45);
  cell.world().step(500);
  EXPECT_NEAR(pt.measured().x(), start.x() + 0.8, 0.01);
  pt.command(5.0, -5.0);
  EXPECT_NEAR(pt.commanded().x(), 1.57, 1e-9);
  EXPECT_NEAR(pt.commanded().y(), -0.5, 1e-9);
}

TEST(SimPhysics, OffCentreClosingPushesTheObject) {
  // The gripper closes 3 cm beside the axis: the first finger to touch pushes
  // the bottle sideways (it slides or tilts) instead of it staying put.
  SimCell cell = motionCell(5);
  const Eigen::Vector3d base = cell.placeObject("water_bottle");
  SimConfig cfg = loadSimConfig(kConfigs);
  SimArm arm(cell.world(), exact(), cfg.arm_motion);
  arm.reset(cfg.arm_home_rad);
  cell.world().step(100);
  const Eigen::Vector3d grasp(base.x() - 0.035, base.y() + 0.03, base.z() + 0.09);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(grasp + Eigen::Vector3d(-0.15, 0, 0.10)),
                                   Eigen::Vector3d(grasp + Eigen::Vector3d(-0.15, 0, 0)), grasp}) {
    arm.commandPose(sideGrasp(p));
    for (int k = 0; k < 60 && arm.state().moving; ++k) cell.world().step(50);
  }
  const Eigen::Vector3d before = bodyPos(cell, "water_bottle");
  arm.commandGripper(0.06);
  cell.world().step(750);
  const Eigen::Vector3d after = bodyPos(cell, "water_bottle");
  EXPECT_GT((after - before).head<2>().norm(), 0.01) << "pushed sideways by the closing finger";
}

namespace {
// The home pose's other wrist branch (j5 -/+ pi, -j6, j7 -/+ pi): the same gripper pose.
ArmJoints otherWristBranch(ArmJoints q) {
  q[4] += q[4] < 0 ? M_PI : -M_PI, q[5] = -q[5], q[6] += q[6] < 0 ? M_PI : -M_PI;
  return q;
}

// Streams a request every camera frame (30 Hz) from `start`: `T` with 2 mm of noise, as the
// paper's servo does; the distance of the true gripper from `T` after `seconds`.
double streamedMiss(SimArm& arm, SimCell& cell, const ArmJoints& start, const Eigen::Isometry3d& T, double seconds) {
  arm.reset(start);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.002);
  for (int frame = 0; frame < int(seconds * 30); ++frame) {
    Eigen::Isometry3d request = T;
    request.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    arm.commandPose(request);
    cell.world().step(17);
  }
  return (arm.truePose().translation() - T.translation()).norm();
}
}  // namespace

TEST(SimArm, RequestsStreamedFromHomeReachTheGoalAcrossABranchChange) {
  // From the home pose's other wrist branch the IK winds the forearm roll onto its limit on the
  // way to a grasp pose in front of the base; reaching it takes a swing in joint space. Requests that
  // arrive every frame must bend the running move (SimArm::blend), not restart a line from the
  // set-point each time: restarted, the swing never completes and the gripper stays centimetres off.
  SimConfig cfg = loadSimConfig(kConfigs);
  const Eigen::Isometry3d T = sideGrasp({0.49, 0.054, 0.157}, {0.62, 0.07, 0});
  for (const bool blend : {true, false}) {
    SimCell cell = motionCell(2);
    SimConfig c = cfg;
    if (!blend) c.arm_motion.blend_distance_m = 0;
    SimArm arm(cell.world(), exact(), c.arm_motion);
    const double miss_m = streamedMiss(arm, cell, otherWristBranch(c.arm_home_rad), T, 6.0);
    if (blend)
      EXPECT_LT(miss_m, 0.006) << "streamed requests did not reach the goal: " << 1000 * miss_m << " mm off";
    else
      EXPECT_GT(miss_m, 0.01) << "the test no longer needs blending (restarted lines reach the goal too)";
  }
}

namespace {
// The farthest the true gripper strays from the straight segment of the last move, from the
// pre-grasp stop in to the grasp (where the object is near), after the stops above the
// pre-grasp stop and at it from `home`, for side grasps across the placement circle.
double worstSweep(const SimConfig& cfg, const ArmJoints& home) {
  double worst_m = 0;
  for (int k = 0; k < 8; ++k) {
    SimCell cell = motionCell(2);
    SimArm arm(cell.world(), exact(), cfg.arm_motion);
    arm.reset(home);
    const double angle = k * M_PI / 4;
    const Eigen::Vector3d object(cfg.placement_centre_m.x() + 0.1 * std::cos(angle),
                                 cfg.placement_centre_m.y() + 0.1 * std::sin(angle), 0.10);
    const Eigen::Vector3d a = Eigen::Vector3d(object.x(), object.y(), 0).normalized();
    Eigen::Isometry3d grasp = sideGrasp(object - 0.045 * a, a);
    Eigen::Isometry3d pre = grasp, above = grasp;
    pre.translation() -= 0.12 * a;
    above.translation() += -0.12 * a + Eigen::Vector3d(0, 0, 0.08);
    for (const Eigen::Isometry3d* stop : {&above, &pre, &grasp}) {
      const Eigen::Vector3d from = arm.truePose().translation(), to = stop->translation();
      try {
        arm.commandPose(*stop);
      } catch (const OutOfReach&) {
        continue;  // near the base: the task skips such a stop too
      }
      for (int f = 0; f < 300 && arm.state().moving; ++f) {
        cell.world().step(17);
        const Eigen::Vector3d p = arm.truePose().translation();
        const double s = std::clamp((p - from).dot(to - from) / std::max(1e-9, (to - from).squaredNorm()), 0.0, 1.0);
        if (stop == &grasp) worst_m = std::max(worst_m, (p - (from + s * (to - from))).norm());
      }
    }
  }
  return worst_m;
}
}  // namespace

TEST(SimArm, FromHomeTheApproachesAcrossThePlacementCircleStayOnTheirLines) {
  // The home pose's wrist branch decides whether the approach needs a wrist flip: from the
  // other branch of the same pose (j5 - pi, -j6, j7 + pi: j5 0.14 rad from its limit) the
  // forearm roll winds onto its limit and the last moves swing the wrist over in joint space,
  // the hand sweeping far off the straight line through the object's neighbourhood.
  const SimConfig cfg = loadSimConfig(kConfigs);
  const double home_m = worstSweep(cfg, cfg.arm_home_rad),
               other_m = worstSweep(cfg, otherWristBranch(cfg.arm_home_rad));
  std::printf("worst sweep off the line: %.1f mm from the configured home, %.1f mm from its other wrist branch\n",
              1000 * home_m, 1000 * other_m);
  EXPECT_LT(home_m, 0.03);
  EXPECT_GT(other_m, 0.06) << "the other branch no longer flips: the test lost its witness";
}
