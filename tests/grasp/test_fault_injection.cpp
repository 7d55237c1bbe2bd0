// Fault injection (grasp/fault_injection.h) on fake drivers: the SPEC grammar, each
// wrapper doing what it says, the same seed giving the same faults; the controller's
// side: which frames the task may use, the workspace guard refusing a pose outside
// its box, and reading the watchdog's stop back from a run log.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/grasp_task.h"

using namespace vsgrasp;

namespace {

constexpr double kPeriod = 1.0 / 30;

using vsgrasp::test::smallCamera;

// Frame k (k = 1, 2, ...) at 100 + k / 30 s: colour k everywhere, depth 1 m everywhere,
// the camera at the base's origin looking along +z.
class CountingCamera : public RgbdCamera {
 public:
  int grabs = 0;
  RgbdFrame grab() override {
    ++grabs;
    RgbdFrame f;
    f.intrinsics = smallCamera();
    f.color = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(grabs % 256));
    f.depth = cv::Mat(120, 160, CV_32FC1, cv::Scalar(1.0));
    f.stamp_s = 100 + grabs * kPeriod;
    f.pose_known = true;
    return f;
  }
  std::string name() const override { return "counting camera"; }
  double now() const { return 100 + grabs * kPeriod; }
};

int colourOf(const RgbdFrame& f) { return f.color.at<cv::Vec3b>(0, 0)[0]; }

// An arm whose clock is set by the test; it records what it is sent.
class RecordingArm : public Arm {
 public:
  double clock = 0;
  std::vector<Eigen::Isometry3d> poses;
  int stops = 0;
  std::string name() const override { return "recording arm"; }
  int joints() const override { return 6; }
  void commandJoints(const JointVector&) override {}
  void commandPose(const Eigen::Isometry3d& T) override { poses.push_back(T); }
  void commandGripper(double) override {}
  void stop() override { ++stops; }
  ArmState state() const override {
    ArmState s;
    s.stamp_s = clock;
    if (!poses.empty()) s.commanded_pose = poses.back();
    return s;
  }
};

class RecordingPanTilt : public PanTilt {
 public:
  double clock = 0;
  std::vector<Eigen::Vector2d> commands;
  int stops = 0;
  std::string name() const override { return "recording mount"; }
  void command(double p, double t) override { commands.emplace_back(p, t); }
  void stop() override { ++stops; }
  PanTiltState state() const override {
    PanTiltState s;
    s.stamp_s = clock;
    if (!commands.empty()) s.commanded = commands.back();
    return s;
  }
};

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace

TEST(FaultSpec, GrammarDefaultsAndCanonicalForm) {
  EXPECT_TRUE(parseFaultSpec("").empty());
  EXPECT_TRUE(parseFaultSpec("none").empty());
  EXPECT_TRUE(parseFaultSpec("  ").empty());
  const FaultSpec s = parseFaultSpec(
      "drop=0.3, freeze=0.05, late=0.1:0.2, nan=0.05:0.4, nan_patch=0.1, pan_tilt_stall=0.5:2, arm_short=0.3, "
      "arm_late=0.2:1.5, camera_dies=20, arm_fails=30");
  EXPECT_DOUBLE_EQ(s.drop.p, 0.3);
  EXPECT_DOUBLE_EQ(s.drop.duration_s, 0);
  EXPECT_DOUBLE_EQ(s.freeze.p, 0.05);
  EXPECT_DOUBLE_EQ(s.freeze.duration_s, 1.0);  // the default
  EXPECT_DOUBLE_EQ(s.late.p, 0.1);
  EXPECT_DOUBLE_EQ(s.late_by_s, 0.2);
  EXPECT_DOUBLE_EQ(s.nan.duration_s, 0.4);
  EXPECT_DOUBLE_EQ(s.nan_patch_radius_m, 0.06);
  EXPECT_DOUBLE_EQ(s.pan_tilt_stall.duration_s, 2);
  EXPECT_DOUBLE_EQ(s.arm_short_fraction, 0.5);
  EXPECT_DOUBLE_EQ(s.arm_late_s, 1.5);
  EXPECT_DOUBLE_EQ(s.camera_dies_s, 20);
  EXPECT_DOUBLE_EQ(s.arm_fails_s, 30);
  EXPECT_FALSE(s.empty());
  const std::string canon = toString(s);
  EXPECT_EQ(canon,
            "drop=0.3:0,freeze=0.05:1,late=0.1:0.2:0,nan=0.05:0.4,nan_patch=0.1:0.06:0,pan_tilt_stall=0.5:2,"
            "arm_short=0.3:0.5,arm_late=0.2:1.5,camera_dies=20,arm_fails=30");
  EXPECT_EQ(toString(parseFaultSpec(canon)), canon);
  EXPECT_EQ(toString(parseFaultSpec("")), "");
  EXPECT_EQ(toString(parseFaultSpec("drop=0")), "") << "probability 0 is off";
}

TEST(FaultSpec, BadSpecsAreNamed) {
  const std::pair<const char*, const char*> bad[] = {
      {"drop", "expected NAME=VALUE"},
      {"drip=0.3", "unknown fault 'drip'"},
      {"drop=0.3,drop=0.2", "'drop' is given twice"},
      {"drop=1.5", "probability 1.5 outside [0, 1]"},
      {"drop=-0.1", "outside [0, 1]"},
      {"drop=abc", "'abc' is not a number"},
      {"drop=0.3:1:2", "drop takes at most 2 value(s)"},
      {"drop=0.3,,freeze=0.1", "empty item"},
      {"drop=0.3,", "empty item"},
      {"late=0.1:0", "lateness (s) 0 outside (0, 10]"},
      {"arm_short=0.2:1", "fraction of the way 1 outside (0, 1)"},
      {"drop=nan", "not a number"},
      {"drop=", "'' is not a number"},
  };
  for (const auto& [spec, message] : bad) {
    try {
      parseFaultSpec(spec);
      ADD_FAILURE() << spec << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << spec << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("faults: ", 0), 0u) << e.what();
    }
  }
}

TEST(FaultyCamera, DropLosesTheGivenFractionOfFramesEachAnEmptyFrameOnTime) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("drop=0.3"), 7);
  int dropped = 0;
  const int n = 3000;
  for (int k = 1; k <= n; ++k) {
    const RgbdFrame f = cam.grab();
    EXPECT_NEAR(f.stamp_s, 100 + k * kPeriod, 1e-9) << "stamped when it was due";
    if (f.depth.empty()) {
      ++dropped;
      EXPECT_TRUE(f.color.empty());
      EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "dropped");
    } else {
      EXPECT_EQ(colourOf(f), k % 256) << "a frame that is delivered is the current one";
    }
  }
  EXPECT_EQ(inner.grabs, n) << "the inner camera's clock goes on";
  EXPECT_EQ(cam.counts().dropped, dropped);
  EXPECT_NEAR(double(dropped) / n, 0.3, 0.03);
}

TEST(FaultyCamera, TheSameSeedGivesTheSameFaultsAndAnotherFaultDoesNotChangeThem) {
  auto pattern = [](const std::string& spec, std::uint64_t seed) {
    CountingCamera inner;
    FaultyCamera cam(inner, parseFaultSpec(spec), seed);
    std::vector<bool> lost;
    for (int k = 0; k < 300; ++k) lost.push_back(cam.grab().depth.empty());
    return lost;
  };
  EXPECT_EQ(pattern("drop=0.3", 5), pattern("drop=0.3", 5));
  EXPECT_NE(pattern("drop=0.3", 5), pattern("drop=0.3", 6));
  // Another fault draws from its own generator: which frames are lost stays the same.
  EXPECT_EQ(pattern("drop=0.3", 5), pattern("drop=0.3,late=0.2", 5));
}

TEST(FaultyCamera, DropWithADurationLosesEveryFrameOfTheOutage) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("drop=0.01:0.5"), 3);
  std::vector<bool> lost;
  for (int k = 0; k < 3000; ++k) lost.push_back(cam.grab().depth.empty());
  // Every run of lost frames is one outage or several back to back: 15 frames (0.5 s) or more.
  int run = 0, runs = 0;
  for (std::size_t k = 0; k <= lost.size(); ++k) {
    if (k < lost.size() && lost[k]) {
      ++run;
      continue;
    }
    if (run > 0 && k < lost.size()) {
      EXPECT_GE(run, 15) << "an outage ending at frame " << k;
    }
    runs += run > 0;
    run = 0;
  }
  EXPECT_GT(runs, 5);
}

TEST(FaultyCamera, FreezeRepeatsTheLastFramesImageAndStampForItsDuration) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("freeze=0.02:0.3"), 11);
  RgbdFrame last;
  int frozen = 0, run = 0, runs = 0;
  for (int k = 1; k <= 3000; ++k) {
    const RgbdFrame f = cam.grab();
    const bool repeat = k > 1 && f.stamp_s == last.stamp_s;
    if (repeat) {
      ++frozen, ++run;
      EXPECT_EQ(colourOf(f), colourOf(last)) << "the same image";
      EXPECT_EQ(cv::norm(f.depth, last.depth, cv::NORM_INF), 0);
      EXPECT_EQ(frameFault(f, last.stamp_s, inner.now(), 0.25), "frozen");
    } else {
      EXPECT_NEAR(f.stamp_s, inner.now(), 1e-9);
      EXPECT_EQ(colourOf(f), k % 256);
      // A freeze lasts 0.3 s: 9 frames at 30 Hz (another may follow at once).
      if (run > 0) {
        EXPECT_EQ(run % 9, 0) << "a freeze of " << run << " frames ending at frame " << k;
      }
      runs += run > 0;
      run = 0;
    }
    last = f;
  }
  EXPECT_EQ(cam.counts().frozen, frozen);
  EXPECT_GT(runs, 20);
}

TEST(FaultyCamera, LateFramesAreThoseExposedThatLongAgoWithTheirStamps) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("late=1:0.2"), 1);
  for (int k = 1; k <= 60; ++k) {
    const RgbdFrame f = cam.grab();
    const double expected = std::max(100 + kPeriod, inner.now() - 0.2);  // the oldest kept, at the start
    EXPECT_NEAR(f.stamp_s, expected, 1e-6) << "frame " << k;
    EXPECT_EQ(colourOf(f), int(std::lround((f.stamp_s - 100) / kPeriod)) % 256) << "its own image";
    if (k > 7) {
      EXPECT_EQ(frameFault(f, -1e300, inner.now(), 0.1), "late") << "older than the mount's state";
    }
  }
  EXPECT_EQ(cam.counts().late, 60);
}

TEST(FaultyCamera, NanBlanksAllDepthAlternatelyNanAndZero) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("nan=1"), 1);
  int nan = 0, zero = 0;
  for (int k = 0; k < 10; ++k) {
    const RgbdFrame f = cam.grab();
    ASSERT_FALSE(f.depth.empty());
    EXPECT_EQ(colourOf(f), (k + 1) % 256) << "colour untouched";
    const float v = f.depth.at<float>(60, 80);
    if (std::isnan(v)) {
      ++nan;
      EXPECT_EQ(cv::countNonZero(f.depth == f.depth), 0) << "every pixel NaN";
    } else {
      ++zero;
      EXPECT_EQ(cv::countNonZero(f.depth), 0) << "every pixel 0";
    }
    EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "no depth");
  }
  EXPECT_EQ(nan, 5);
  EXPECT_EQ(zero, 5);
}

TEST(FaultyCamera, NanPatchBlanksTheDepthAroundTheGripperOnly) {
  CountingCamera inner;
  const Eigen::Vector3d gripper(0.1, 0.0, 1.0);  // 1 m ahead: 13 px right of the centre
  FaultyCamera cam(inner, parseFaultSpec("nan_patch=1:0.05"), 1, [&] { return std::optional(gripper); });
  const RgbdFrame f = cam.grab();
  const Eigen::Vector2d uv = f.intrinsics.project(gripper);  // (92.5, 59.5); radius 130 * 0.05 = 6.5 px
  EXPECT_TRUE(std::isnan(f.depth.at<float>(int(uv.y()), int(uv.x()))));
  EXPECT_TRUE(std::isnan(f.depth.at<float>(int(uv.y()), int(uv.x()) + 5)));
  EXPECT_EQ(f.depth.at<float>(int(uv.y()), int(uv.x()) + 9), 1.0f);
  EXPECT_EQ(f.depth.at<float>(10, 10), 1.0f);
  const int blanked = int(f.depth.total()) - cv::countNonZero(f.depth == f.depth);
  EXPECT_NEAR(blanked, M_PI * 6.5 * 6.5, 20);
  EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "") << "a patch leaves the frame usable";
  EXPECT_EQ(cam.counts().patched, 1);
}

TEST(FaultyCamera, CameraDiesAfterItsTime) {
  CountingCamera inner;
  FaultyCamera cam(inner, parseFaultSpec("camera_dies=0.5"), 1);
  for (int k = 0; k < 16; ++k) cam.grab();  // 0.5 s after the first
  try {
    cam.grab();
    ADD_FAILURE() << "a dead camera delivered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera_dies=0.5"), std::string::npos) << e.what();
  }
}

TEST(FaultyPanTilt, AStallHoldsTheMountAndCarriesOutTheLastRequestAfterIt) {
  RecordingPanTilt inner;
  FaultyPanTilt mount(inner, parseFaultSpec("pan_tilt_stall=1:1"), 1);
  inner.clock = 10;
  mount.command(0.1, 0.2);  // starts a 1 s stall
  EXPECT_TRUE(inner.commands.empty());
  EXPECT_EQ(inner.stops, 1) << "it stops where it is";
  inner.clock = 10.5;
  mount.command(0.3, 0.4);  // held as well
  EXPECT_TRUE(inner.commands.empty());
  EXPECT_EQ(mount.state().commanded, Eigen::Vector2d(0.3, 0.4)) << "the state reports the request";
  EXPECT_TRUE(inner.commands.empty());
  inner.clock = 11.0;
  EXPECT_EQ(mount.state().commanded, Eigen::Vector2d(0.3, 0.4));
  ASSERT_EQ(inner.commands.size(), 1u) << "carried out when the stall is over";
  EXPECT_EQ(inner.commands[0], Eigen::Vector2d(0.3, 0.4));
  EXPECT_EQ(mount.counts().mount_stalls, 1);
  EXPECT_EQ(mount.counts().mount_commands_held, 2);

  RecordingPanTilt inner2;
  FaultyPanTilt healthy(inner2, parseFaultSpec("pan_tilt_stall=0:1"), 1);
  healthy.command(0.1, 0.2);
  EXPECT_EQ(inner2.commands.size(), 1u);
}

TEST(FaultyArm, ShortCommandsGoPartOfTheWayAndTheStateReportsTheRequest) {
  RecordingArm inner;
  FaultyArm arm(inner, parseFaultSpec("arm_short=1:0.25"), 1);
  inner.poses.push_back(at(0.4, 0.0, 0.2));  // where it was commanded before
  arm.commandPose(at(0.6, 0.2, 0.2));
  ASSERT_EQ(inner.poses.size(), 2u);
  EXPECT_TRUE(inner.poses[1].translation().isApprox(Eigen::Vector3d(0.45, 0.05, 0.2), 1e-12));
  EXPECT_TRUE(arm.state().commanded_pose.translation().isApprox(Eigen::Vector3d(0.6, 0.2, 0.2), 1e-12));
  EXPECT_EQ(arm.counts().arm_short, 1);
}

TEST(FaultyArm, LateCommandsReachTheArmAfterTheirDelay) {
  RecordingArm inner;
  FaultyArm arm(inner, parseFaultSpec("arm_late=1:0.5"), 1);
  inner.clock = 5;
  arm.commandPose(at(0.5, 0, 0.1));
  EXPECT_TRUE(inner.poses.empty());
  EXPECT_TRUE(arm.state().commanded_pose.translation().isApprox(Eigen::Vector3d(0.5, 0, 0.1)));
  inner.clock = 5.3;
  arm.state();
  EXPECT_TRUE(inner.poses.empty());
  arm.commandPose(at(0.6, 0, 0.1));  // replaces the pending one, late again
  inner.clock = 5.79;
  arm.state();
  EXPECT_TRUE(inner.poses.empty());
  inner.clock = 5.8;
  arm.state();
  ASSERT_EQ(inner.poses.size(), 1u);
  EXPECT_TRUE(inner.poses[0].translation().isApprox(Eigen::Vector3d(0.6, 0, 0.1)));
  // stop() drops a pending command.
  arm.commandPose(at(0.7, 0, 0.1));
  arm.stop();
  inner.clock = 10;
  arm.state();
  EXPECT_EQ(inner.poses.size(), 1u);
  EXPECT_EQ(inner.stops, 1);
}

TEST(FaultyArm, ArmFailsAfterItsTime) {
  RecordingArm inner;
  FaultyArm arm(inner, parseFaultSpec("arm_fails=1"), 1);
  inner.clock = 3;
  arm.commandPose(at(0.5, 0, 0.1));
  inner.clock = 4.5;
  EXPECT_THROW(arm.commandPose(at(0.5, 0, 0.1)), Error);
  arm.stop();  // stopping still works
  EXPECT_EQ(inner.stops, 1);
}

TEST(FaultInjector, NoFaultsPassEverythingThrough) {
  CountingCamera camera;
  RecordingArm arm;
  RecordingPanTilt mount;
  FaultInjector f(FaultSpec{}, 1, camera, arm, mount);
  for (int k = 1; k <= 100; ++k) {
    const RgbdFrame frame = f.camera().grab();
    EXPECT_EQ(colourOf(frame), k % 256);
    EXPECT_NEAR(frame.stamp_s, 100 + k * kPeriod, 1e-12);
  }
  f.arm().commandPose(at(0.5, 0, 0));
  f.panTilt().command(0.1, 0.2);
  EXPECT_EQ(arm.poses.size(), 1u);
  EXPECT_EQ(mount.commands.size(), 1u);
  EXPECT_EQ(f.camera().name(), "counting camera");
  EXPECT_EQ(f.counts().frames, 100);
  EXPECT_EQ(f.counts().dropped + f.counts().frozen + f.counts().late + f.counts().no_depth, 0);
}

TEST(FrameFault, WhichFramesTheTaskMayUse) {
  CountingCamera camera;
  RgbdFrame f = camera.grab();
  EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "");
  EXPECT_EQ(frameFault(f, f.stamp_s - kPeriod, f.stamp_s + 0.2, 0.25), "") << "a frame as old as allowed";
  EXPECT_EQ(frameFault(f, f.stamp_s, f.stamp_s, 0.25), "frozen");
  EXPECT_EQ(frameFault(f, f.stamp_s + kPeriod, f.stamp_s, 0.25), "late") << "older than the last valid one";
  EXPECT_EQ(frameFault(f, -1e300, f.stamp_s + 0.3, 0.25), "late") << "older than the mount's state";
  f.depth.setTo(0.0);
  f.depth.at<float>(3, 4) = 0.9f;
  EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "") << "one valid pixel";
  f.depth.at<float>(3, 4) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(frameFault(f, -1e300, f.stamp_s, 0.25), "no depth");
}

TEST(WorkspaceGuard, ACommandOutsideTheBoxIsRefusedBeforeItReachesTheArm) {
  RecordingArm inner;
  WorkspaceBox box;
  box.min_m = Eigen::Vector3d(0.2, -0.5, 0.0);
  box.max_m = Eigen::Vector3d(0.9, 0.5, 0.6);
  const Eigen::Vector3d centre(0, 0, 0.1);  // the grasp centre 10 cm along z_G
  WorkspaceGuard guard(inner, box, centre);
  guard.commandPose(at(0.5, 0, 0.2));
  EXPECT_EQ(inner.poses.size(), 1u);
  EXPECT_EQ(guard.refused(), 0);
  try {
    guard.commandPose(at(0.5, 0, 0.55));  // grasp centre at z 0.65
    ADD_FAILURE() << "accepted";
  } catch (const OutsideWorkspace& e) {
    EXPECT_NE(std::string(e.what()).find("outside the workspace"), std::string::npos) << e.what();
    const OutOfReach& as_out_of_reach = e;  // the task's callers try another pose, as for one out of reach
    (void)as_out_of_reach;
  }
  EXPECT_THROW(guard.commandPose(at(0.1, 0, 0.2)), OutsideWorkspace);
  EXPECT_THROW(guard.commandPose(at(0.5, std::numeric_limits<double>::quiet_NaN(), 0.2)), OutsideWorkspace);
  EXPECT_EQ(inner.poses.size(), 1u) << "nothing outside reached the arm";
  EXPECT_EQ(guard.refused(), 3);
  EXPECT_TRUE(box.contains(Eigen::Vector3d(0.2, -0.5, 0.0))) << "the faces are inside";
  EXPECT_FALSE(box.contains(Eigen::Vector3d(0.2, -0.5, -1e-9)));
}

TEST(RunLogChecks, WatchdogLatencyAndCommandsOutsideAreReadFromTheSteps) {
  std::vector<StepRecord> steps;
  for (int k = 0; k < 40; ++k) {
    StepRecord s;
    s.time_s = k * kPeriod;
    s.last_valid_frame_s = std::min(k, 20) * kPeriod;
    s.commanded = Eigen::Vector3d(0.5, 0, 0.2);
    steps.push_back(s);
  }
  WorkspaceBox box;
  box.min_m = Eigen::Vector3d(0.2, -0.5, 0.0);
  box.max_m = Eigen::Vector3d(0.9, 0.5, 0.6);
  EXPECT_FALSE(watchdogStopOf(steps, 0.5));
  EXPECT_EQ(stepsCommandedOutside(steps, box), 0);
  steps[36].watchdog_stop = true;  // deadline 20/30 + 0.5 = 35/30: one period late
  steps[3].commanded.z() = 0.7;
  const auto w = watchdogStopOf(steps, 0.5);
  ASSERT_TRUE(w);
  EXPECT_NEAR(w->period_s, kPeriod, 1e-12);
  EXPECT_NEAR(w->last_valid_s, 20 * kPeriod, 1e-12);
  EXPECT_NEAR(w->stop_s, 36 * kPeriod, 1e-12);
  EXPECT_NEAR(w->latency_periods, 1.0, 1e-9);
  EXPECT_EQ(stepsCommandedOutside(steps, box), 1);
}
