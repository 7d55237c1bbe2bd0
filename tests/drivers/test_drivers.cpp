// The real drivers and the driver-side helpers, without the simulator.
#include <gtest/gtest.h>

#include <cmath>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/drivers/clock_mapped_pan_tilt.h"
#include "vsgrasp/drivers/pan_tilt_history.h"
#include "vsgrasp/drivers/rgbd_camera.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {
PanTiltState sample(double t, double pan, double tilt) {
  PanTiltState s;
  s.stamp_s = t;
  s.measured = {pan, tilt};
  return s;
}
}  // namespace

// No device has this URI, so the constructor must fail whatever is plugged in: the
// message names the device asked for and what to do about it.
TEST(Drivers, OpenNI2WithoutTheNamedDeviceSaysWhichAndWhatToDo) {
  EXPECT_ERROR_MENTIONS(OpenNI2Camera("vsgrasp-test-absent-device"), "no OpenNI2 device",
                        "OpenNI2 device 'vsgrasp-test-absent-device'", "plug in an Asus Xtion PRO LIVE or Kinect",
                        "USB permissions", "docs/real-robot.md");
}

// The first device: on a machine with none (CI), the same error naming "the first OpenNI2 device".
TEST(Drivers, OpenNI2WithoutAnyDeviceSaysSo) {
  try {
    OpenNI2Camera cam;
    GTEST_SKIP() << "an OpenNI2 device is connected: " << cam.name();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no OpenNI2 device: cannot open the first OpenNI2 device"), std::string::npos) << m;
    EXPECT_NE(m.find("plug in"), std::string::npos) << m;
  }
}

TEST(Drivers, DatasetCameraEndsWithAClearError) {
  TempDir dir;
  writePngPair(dir / "pair", SyntheticScene{}.render(kinectDefaultIntrinsics(), Eigen::Isometry3d::Identity()));
  DatasetCamera cam(dir / "pair");
  EXPECT_NO_THROW(cam.grab());
  EXPECT_ERROR_MENTIONS(cam.grab(), "end of the recorded frames");
  EXPECT_TRUE(cam.finished());
}

// A mount panning at 2 rad/s, sampled every 10 ms: a frame exposed between two
// samples gets the pose between them, not the newest one.
TEST(PanTiltHistory, InterpolatesAMovingMountAtTheFrameStamp) {
  PanTiltHistory h(1.0);
  const double speed = 2.0;
  for (int k = 0; k <= 100; ++k) h.add(sample(0.01 * k, speed * 0.01 * k, 0.5 - 0.01 * k));
  bool outside = true;
  const Eigen::Vector2d at = h.at(0.4567, &outside);
  EXPECT_FALSE(outside);
  EXPECT_NEAR(at.x(), speed * 0.4567, 1e-9);
  EXPECT_NEAR(at.y(), 0.5 - 0.4567, 1e-9);
  // Read after a 33 ms frame period instead, the pan would be off by 66 mrad.
  EXPECT_GT(std::abs(h.at(0.4567 + 0.033).x() - at.x()), 0.06);
}

TEST(PanTiltHistory, HoldsTheEndsAndSaysSo) {
  PanTiltHistory h(0.5);
  EXPECT_ERROR_MENTIONS(h.at(0.0), "no measurement");
  h.add(sample(1.0, 0.1, 0.2));
  h.add(sample(1.1, 0.3, 0.2));
  bool outside = false;
  EXPECT_NEAR(h.at(2.0, &outside).x(), 0.3, 1e-12);
  EXPECT_TRUE(outside);
  EXPECT_NEAR(h.at(0.5, &outside).x(), 0.1, 1e-12);
  EXPECT_TRUE(outside);
  EXPECT_NEAR(h.at(1.1, &outside).x(), 0.3, 1e-12);
  EXPECT_FALSE(outside);
}

TEST(PanTiltHistory, ForgetsWhatIsOlderThanItsSpanAndRefusesTimeTravel) {
  PanTiltHistory h(0.1);
  for (int k = 0; k < 1000; ++k) h.add(sample(0.01 * k, k, 0));
  EXPECT_LE(h.size(), 13u) << "about span / period samples kept";
  EXPECT_NEAR(h.at(9.955).x(), 995.5, 1e-9);
  EXPECT_ERROR_MENTIONS(h.add(sample(5.0, 0, 0)), "older than the last sample");
  const double last = 0.01 * 999;
  h.add(sample(last, 7, 0));  // the same stamp again replaces the sample
  EXPECT_NEAR(h.at(last).x(), 7, 1e-12);
  EXPECT_ERROR_MENTIONS(PanTiltHistory(0.0), "span");
}

// The arm's estimated pose, as the task keeps it (profile track.arm_pose: at_exposure): a
// frame late by the camera's latency is paired with the pose at its exposure.
TEST(ArmPoseHistory, InterpolatesPositionAndTurnAtTheFrameStamp) {
  ArmPoseHistory h(1.0);
  for (int k = 0; k <= 10; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.4 + 0.03 * k, 0, 0.2);  // 30 mm per 33 ms: 0.9 m/s
    T.linear() = Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    h.add(0.033 * k, T);
  }
  bool outside = true;
  const Eigen::Isometry3d at = h.at(0.033 * 4.5, &outside);
  EXPECT_FALSE(outside);
  EXPECT_NEAR(at.translation().x(), 0.4 + 0.03 * 4.5, 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(at.linear()).angle(), 0.02 * 4.5, 1e-9);
  EXPECT_NEAR(at.linear().determinant(), 1.0, 1e-12);
  // Read 100 ms later (the harsh world's latency), the pose would be 90 mm off.
  EXPECT_NEAR((h.at(0.033 * 4.5 + 0.099).translation() - at.translation()).norm(), 0.09, 1e-9);
  EXPECT_ERROR_MENTIONS(h.add(0.1, Eigen::Isometry3d::Identity()), "arm pose history", "older than the last");
}

namespace {

// A mount whose state is whatever the test sets: the stamp of the driver's last reply.
class ScriptedPanTilt : public PanTilt {
 public:
  std::string name() const override { return "scripted"; }
  void command(double, double) override {}
  void stop() override {}
  PanTiltState state() const override { return s; }
  PanTiltState s;
};

}  // namespace

TEST(ClockMappedPanTilt, TheSameReplyKeepsItsStampWhileTheFramesClockStandsStill) {
  ScriptedPanTilt mount;
  double offset = 100;  // frames' clock minus the steady clock
  ClockMappedPanTilt mapped(mount, [&] { return offset; });
  PanTiltHistory history;
  mount.s.stamp_s = 5.0;
  EXPECT_DOUBLE_EQ(mapped.state().stamp_s, 105.0);
  history.add(mapped.state());
  // A simulated clock stands still while the steady clock runs on: the offset shrinks.
  offset = 99.9;
  EXPECT_DOUBLE_EQ(mapped.state().stamp_s, 105.0) << "the same reply, read again, keeps its stamp";
  EXPECT_NO_THROW(history.add(mapped.state()));
  // A newer reply while the offset is still shrinking: never older than the one before it.
  mount.s.stamp_s = 5.05;
  offset = 99.8;
  EXPECT_DOUBLE_EQ(mapped.state().stamp_s, 105.0);
  EXPECT_NO_THROW(history.add(mapped.state()));
  // The clocks run together again: the reply's own time on the frames' clock.
  mount.s.stamp_s = 6.0;
  EXPECT_DOUBLE_EQ(mapped.state().stamp_s, 105.8);
  EXPECT_NO_THROW(history.add(mapped.state()));
}

TEST(ClockMappedPanTilt, AFaultPassesThroughUnstamped) {
  ScriptedPanTilt mount;
  ClockMappedPanTilt mapped(mount, [] { return 1.0; });
  mount.s.fault = "no reply from servo 1";
  mount.s.stamp_s = -1;
  const PanTiltState s = mapped.state();
  EXPECT_EQ(s.fault, "no reply from servo 1");
  EXPECT_EQ(s.stamp_s, -1);
  EXPECT_EQ(mapped.name(), "scripted");
}
