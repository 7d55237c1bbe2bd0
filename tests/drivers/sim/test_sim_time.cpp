// Time in the simulated world (sim_clock.h): the camera's latency, compute measured
// or free, and the orientation part of the arm's error.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "../../test_util.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/sim/sim_arm.h"
#include "vsgrasp/sim/sim_cell.h"
#include "vsgrasp/sim/sim_clock.h"

using namespace vsgrasp;
using vsgrasp::test::sideGrasp;

namespace {

SimConfig harsh() { return loadSimConfig(kConfigs); }

SimTimeParams timing(double latency_s, ComputeTime compute, double scale = 1) {
  SimTimeParams p;
  p.camera_latency_s = latency_s, p.compute = compute, p.compute_scale = scale;
  return p;
}

double turnBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::Quaterniond(a.linear()).angularDistance(Eigen::Quaterniond(b.linear()));
}

}  // namespace

// A frame reaches the controller `latency` after its exposure and is stamped with the
// exposure; while the mount pans, its camera pose is the one at the exposure, not now.
TEST(SimCamera, FramesArriveTheirLatencyLateStampedAndPosedAtTheirExposure) {
  const SimConfig c = harsh();
  SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  const int cam = cell.world().cameraId(c.camera);
  SimClock clock(cell.world(), timing(0.100, ComputeTime::free));
  SimPanTilt pt(cell.world(), 1.0);
  pt.setClock(&clock);
  SimCamera camera(cell, &clock);
  std::vector<std::pair<double, Eigen::Isometry3d>> poses;  // the camera's pose before every physics step
  const int hook =
      cell.world().addPreStep([&] { poses.emplace_back(cell.world().time(), cell.world().cameraPose(cam)); });
  pt.command(pt.measured().x() + 1.0, pt.measured().y());  // panning at 1 rad/s for a second
  const double dt = cell.world().timestep(), period = 1.0 / c.rate_hz;
  double last = -1;
  for (int k = 0; k < 12; ++k) {
    const RgbdFrame f = camera.grab();
    const double now = cell.world().time();
    EXPECT_NEAR(now - f.stamp_s, 0.100, dt) << "frame " << k;
    if (last >= 0) EXPECT_NEAR(f.stamp_s - last, period, dt) << "frame " << k << ": none dropped or repeated";
    last = f.stamp_s;
    const auto exposed =
        std::find_if(poses.begin(), poses.end(), [&](const auto& p) { return p.first >= f.stamp_s - dt / 2; });
    ASSERT_NE(exposed, poses.end());
    EXPECT_LT(turnBetween(f.T_base_camera, exposed->second), 1e-9) << "frame " << k << ": posed at its exposure";
    // Moving for longer than the latency: the camera has turned on since (1 rad/s x 0.1 s).
    if (k >= 4) EXPECT_GT(turnBetween(f.T_base_camera, cell.world().cameraPose(cam)), 0.05) << "frame " << k;
  }
  cell.world().removePreStep(hook);
  // Without latency and with free compute, the lock-step of before: rendered as delivered.
  SimClock lock(cell.world(), timing(0, ComputeTime::free));
  SimCamera lockstep(cell, &lock);
  const RgbdFrame f = lockstep.grab();
  EXPECT_DOUBLE_EQ(f.stamp_s, cell.world().time());
  EXPECT_EQ(lockstep.framesExposed(), 0);
}

// Measured: the physics advances by the controller's wall time between driver calls
// (times the scale), the drivers' own time not counted; free: not at all.
TEST(SimClock, MeasuredComputeAdvancesThePhysicsByTheControllersTime) {
  SimCell cell(harsh(), loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  SimPanTilt pt(cell.world(), 1.0);
  for (const double scale : {1.0, 3.0}) {
    SimClock clock(cell.world(), timing(0, ComputeTime::measured, scale));
    pt.setClock(&clock);
    pt.state();  // the first call starts the stopwatch
    const double t0 = cell.world().time();
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
    pt.state();
    const double advanced = cell.world().time() - t0;
    // sleep_for waits at least 40 ms; a loaded machine may add to it, never take from it.
    EXPECT_GE(advanced, scale * 0.040 - cell.world().timestep()) << "scale " << scale;
    EXPECT_LT(advanced, scale * 0.040 + 1.0) << "scale " << scale;
    EXPECT_NEAR(clock.computeTotal_s(), advanced, cell.world().timestep()) << "all of it stepped, none lost";
  }
  SimClock free(cell.world(), timing(0, ComputeTime::free));
  pt.setClock(&free);
  pt.state();
  const double t0 = cell.world().time();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  pt.state();
  EXPECT_EQ(cell.world().time(), t0);
  pt.setClock(nullptr);
}

// A slow controller misses frames: the camera exposes on at its rate, a grab returns the
// newest frame delivered by then, and the frames between are dropped.
TEST(SimClock, ASlowControllerGetsTheNewestFrameAndTheOthersAreDropped) {
  const SimConfig c = harsh();
  SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  SimClock clock(cell.world(), timing(0.050, ComputeTime::measured));
  SimCamera camera(cell, &clock);
  const double period = 1.0 / c.rate_hz, dt = cell.world().timestep();
  RgbdFrame f = camera.grab();
  for (int k = 0; k < 3; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(120));  // perception takes 4 frame periods
    const double before = f.stamp_s;
    f = camera.grab();
    const double now = cell.world().time();
    EXPECT_GE(f.stamp_s - before, 3 * period - dt) << "grab " << k << ": frames exposed meanwhile were dropped";
    EXPECT_LE(now - f.stamp_s, 0.050 + period + dt) << "grab " << k << ": the newest delivered frame";
    EXPECT_GE(now - f.stamp_s, 0.050 - dt) << "grab " << k;
  }
}

// The orientation part of the arm's error turns the gripper basis; the controller's
// estimate does not know it (it believes the commanded pose was reached).
TEST(SimArm, TheOrientationErrorTurnsTheGripperAndTheEstimateDoesNotKnow) {
  SimConfig c = harsh();
  SimCell cell(c, loadObjectCatalog(kConfigs + "/objects.yaml"), 1);
  ArmErrorParams e;
  e.sigma_m = e.drift_step_m = 0;
  e.orientation_error_deg = 3.0;
  SimArm arm(cell.world(), e, c.arm_motion);
  arm.reset(c.arm_home_rad);
  const Eigen::Isometry3d T = sideGrasp({0.49, 0.02, 0.16});
  arm.commandPose(T);
  cell.world().step(3000);
  const double turn = arm.lastOrientationError().norm();
  EXPECT_GT(turn, 0.1 * M_PI / 180) << "a 3 deg per-axis draw";
  EXPECT_LT(turn, 20 * M_PI / 180);
  EXPECT_NEAR(turnBetween(arm.truePose(), T), turn, 0.005);
  EXPECT_LT(turnBetween(arm.state().estimated_pose, T), 0.005);
  EXPECT_LT((arm.truePose().translation() - T.translation()).norm(), 0.003) << "no position error drawn";
}
