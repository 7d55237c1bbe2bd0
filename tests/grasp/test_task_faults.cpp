// The task loop on fake drivers (no simulator): whatever a driver or perception
// throws ends the task as Outcome::Error naming its source, with the arm and the
// pan-tilt stopped; frames it cannot use for watchdog_s stop the arm within one
// control period (Outcome::WatchdogStop).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <new>
#include <optional>
#include <system_error>
#include <vector>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/fault_injection.h"
#include "vsgrasp/grasp/grasp_task.h"

using namespace vsgrasp;

namespace {

enum class Kind { VsgraspError, CvException, SystemError, BadAlloc, NotAnException };
const Kind kKinds[] = {Kind::VsgraspError, Kind::CvException, Kind::SystemError, Kind::BadAlloc, Kind::NotAnException};

[[noreturn]] void throwKind(Kind k) {
  switch (k) {
    case Kind::VsgraspError:
      throw Error("device gone");
    case Kind::CvException:
      throw cv::Exception(cv::Error::StsError, "device gone", "fake", "fake.cpp", 1);
    case Kind::SystemError:
      throw std::system_error(std::make_error_code(std::errc::io_error), "device gone");
    case Kind::BadAlloc:
      throw std::bad_alloc();
    case Kind::NotAnException:
      throw 42;
  }
  throw 0;
}
// What the error message carries of each kind.
const char* mark(Kind k) {
  switch (k) {
    case Kind::BadAlloc:
      return "bad_alloc";
    case Kind::NotAnException:
      return "unknown exception";
    default:
      return "device gone";
  }
}

// Counts calls and throws `kind` at call number `at` (0: never).
struct Trap {
  int at = 0;
  Kind kind = Kind::VsgraspError;
  int calls = 0;
  void tick() {
    if (++calls == at) throwKind(kind);
  }
};

using vsgrasp::test::smallCamera;

// Black frames at 30 Hz with depth only in a small square (a frame with no depth at all
// is not used: the watchdog's business); at call `corrupt_at` a frame whose depth does
// not match its colour.
class FakeCamera : public RgbdCamera {
 public:
  Trap trap;
  int corrupt_at = 0;
  RgbdFrame grab() override {
    trap.tick();
    RgbdFrame f = makeEmptyFrame(smallCamera());
    f.depth(cv::Rect(70, 50, 8, 8)).setTo(1.0);
    f.stamp_s = 100 + trap.calls / 30.0;
    if (trap.calls == corrupt_at) f.depth = cv::Mat(7, 5, CV_64FC3, cv::Scalar::all(1));
    return f;
  }
  std::string name() const override { return "fake0"; }
};

class FakeArm : public Arm {
 public:
  Trap trap;  // on state()
  int stops = 0;
  std::string name() const override { return "fake arm"; }
  int joints() const override { return 6; }
  void commandJoints(const JointVector&) override {}
  void commandPose(const Eigen::Isometry3d&) override {}
  void commandGripper(double) override {}
  void stop() override { ++stops; }
  ArmState state() const override {
    const_cast<Trap&>(trap).tick();
    return ArmState();
  }
};

class FakePanTilt : public PanTilt {
 public:
  Trap trap;  // on state()
  int stops = 0;
  std::string name() const override { return "fake mount"; }
  void command(double, double) override {}
  void stop() override { ++stops; }
  PanTiltState state() const override {
    const_cast<Trap&>(trap).tick();
    PanTiltState s;
    s.stamp_s = 100 + trap.calls / 30.0;
    s.commanded = s.measured = Eigen::Vector2d(0, 0.5);
    return s;
  }
};

class QuietReferee : public GraspReferee {
 public:
  Phase last = Phase::Detect;
  void onPhase(Phase p) override { last = p; }
  bool touchedBeforeClosing() const override { return false; }
  bool objectKnockedOver() const override { return false; }
  bool heldByBothFingers() const override { return false; }
  double objectRise_m() const override { return 0; }
};

GraspTask makeTask(double detection_timeout_s = 30) {
  GraspTaskInputs in;
  in.config = loadGraspConfig(kConfigs + "/grasp.yaml");
  in.config.detection_timeout_s = detection_timeout_s;
  in.robot = loadRobotModel(kConfigs + "/robot.yaml");
  in.object = loadObjectCatalog(kConfigs + "/objects.yaml").find("water_bottle");
  in.detector = loadDetectorParams(kConfigs + "/perception.yaml");
  in.position_filter = loadPositionFilterParams(kConfigs + "/perception.yaml");
  in.gripper = loadGripperTrackerParams(kConfigs + "/perception.yaml");
  ReferenceDatabase db;  // one reference without features: nothing is ever detected
  db.object = in.object.name;
  db.feature_params = in.detector.features;
  db.references.emplace_back();
  return GraspTask(in, std::move(db));
}

struct Drivers {
  FakeCamera camera;
  FakeArm arm;
  FakePanTilt pan_tilt;
  QuietReferee referee;
};

void expectFault(const GraspResult& r, const Drivers& d, const std::string& source, Kind k) {
  EXPECT_EQ(r.outcome, Outcome::Error);
  EXPECT_EQ(r.error.rfind(source + ": ", 0), 0u) << "'" << r.error << "' should start with '" << source << ": '";
  EXPECT_NE(r.error.find(mark(k)), std::string::npos) << r.error;
  EXPECT_GE(d.arm.stops, 1) << "the arm is stopped";
  EXPECT_GE(d.pan_tilt.stops, 1) << "the pan-tilt is stopped";
  EXPECT_EQ(d.referee.last, Phase::Done);
}
}  // namespace

TEST(GraspTaskFaults, EveryKindFromEveryDriverEndsInAnErrorNamingItsSource) {
  GraspTask task = makeTask();
  int steps = 0;
  task.on_step = [&](const StepRecord&) { ++steps; };
  for (Kind k : kKinds) {
    {
      Drivers d;
      d.camera.trap = {4, k};
      const GraspResult r = task.run(d.camera, d.arm, d.pan_tilt, d.referee);
      expectFault(r, d, "camera 'fake0'", k);
      EXPECT_NEAR(r.time_s, 2 / 30.0, 1e-9) << "ends at the fault: the last good frame's time";
    }
    {
      Drivers d;
      d.arm.trap = {3, k};
      expectFault(task.run(d.camera, d.arm, d.pan_tilt, d.referee), d, "arm 'fake arm'", k);
      EXPECT_EQ(d.camera.trap.calls, 3);
    }
    {
      Drivers d;
      d.pan_tilt.trap = {5, k};
      expectFault(task.run(d.camera, d.arm, d.pan_tilt, d.referee), d, "pan-tilt 'fake mount'", k);
    }
  }
  EXPECT_GT(steps, 0);
}

TEST(GraspTaskFaults, ABadFrameIsAPerceptionFault) {
  GraspTask task = makeTask();
  Drivers d;
  d.camera.corrupt_at = 3;
  const GraspResult r = task.run(d.camera, d.arm, d.pan_tilt, d.referee);
  EXPECT_EQ(r.outcome, Outcome::Error);
  EXPECT_EQ(r.error.rfind("perception: ", 0), 0u) << r.error;
  EXPECT_GE(d.arm.stops, 1);
  EXPECT_GE(d.pan_tilt.stops, 1);
}

TEST(GraspTaskFaults, ACallbackThatThrowsIsATaskFault) {
  GraspTask task = makeTask();
  task.on_step = [](const StepRecord& s) {
    if (s.time_s > 0.05) throw std::runtime_error("disk full");
  };
  Drivers d;
  const GraspResult r = task.run(d.camera, d.arm, d.pan_tilt, d.referee);
  EXPECT_EQ(r.outcome, Outcome::Error);
  EXPECT_EQ(r.error, "task: disk full");
  EXPECT_GE(d.arm.stops, 1);
  EXPECT_GE(d.pan_tilt.stops, 1);
}

TEST(GraspTaskFaults, NoFaultNoErrorAndNoStop) {
  GraspTask task = makeTask(0.5);  // nothing to detect: the detection timeout ends it
  Drivers d;
  const GraspResult r = task.run(d.camera, d.arm, d.pan_tilt, d.referee);
  EXPECT_EQ(r.outcome, Outcome::ObjectNotDetected);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_GT(r.time_s, 0.5);
  EXPECT_EQ(d.arm.stops, 0);
  EXPECT_EQ(d.pan_tilt.stops, 0);
}

// A mount panning at 2 rad/s that the task can only read one frame period
// (33 ms) after each exposure: the pose paired with a frame is the mount's at
// the frame's stamp (interpolated in its stamped history), not the newest one.
class LateMovingPanTilt : public PanTilt {
 public:
  explicit LateMovingPanTilt(const FakeCamera& camera) : camera_(camera) {}
  static constexpr double kSpeed = 2.0, kReadDelay = 0.033;
  static double panAt(double stamp_s) { return -1.0 + kSpeed * (stamp_s - 100); }
  std::string name() const override { return "late mount"; }
  void command(double, double) override {}
  void stop() override {}
  PanTiltState state() const override {
    PanTiltState s;
    s.stamp_s = 100 + camera_.trap.calls / 30.0 + kReadDelay;  // the last exposure, 33 ms ago
    s.commanded = s.measured = Eigen::Vector2d(panAt(s.stamp_s), 0.5);
    return s;
  }

 private:
  const FakeCamera& camera_;
};

TEST(GraspTaskMount, EachFrameGetsTheMountPoseAtItsExposureStamp) {
  GraspTask task = makeTask(0.5);
  Drivers d;
  LateMovingPanTilt mount(d.camera);
  std::vector<StepRecord> steps;
  task.on_step = [&](const StepRecord& s) { steps.push_back(s); };
  task.run(d.camera, d.arm, mount, d.referee);
  ASSERT_GT(steps.size(), 10u);
  for (std::size_t k = 1; k < steps.size(); ++k) {  // the first frame has no earlier sample to interpolate from
    const double exposure = 100 + double(k + 1) / 30.0;
    EXPECT_NEAR(steps[k].pan_tilt_rad.x(), LateMovingPanTilt::panAt(exposure), 1e-9) << "frame " << k;
    EXPECT_NEAR(steps[k].pan_tilt_rad.y(), 0.5, 1e-12);
  }
  // Reading the mount after grab() instead would be 66 mrad off at 2 rad/s.
  EXPECT_GT(std::abs(LateMovingPanTilt::panAt(100 + 2 / 30.0 + LateMovingPanTilt::kReadDelay) -
                     LateMovingPanTilt::panAt(100 + 2 / 30.0)),
            0.06);
}

// ---- The watchdog on hand-made frame sequences ------------------------------

namespace {

enum class Bad { Dropped, Frozen, Late, NanDepth, ZeroDepth };
const Bad kBad[] = {Bad::Dropped, Bad::Frozen, Bad::Late, Bad::NanDepth, Bad::ZeroDepth};
const char* why(Bad b) {
  switch (b) {
    case Bad::Dropped:
      return "dropped";
    case Bad::Frozen:
      return "frozen";
    case Bad::Late:
      return "late";
    default:
      return "no depth";
  }
}

// Frame k (k = 1, 2, ...) is due at 100 + k / 30 s, as the fake mount's state; `bad(k)`
// says whether it comes as it should or broken in one way.
class ScriptedCamera : public RgbdCamera {
 public:
  std::function<std::optional<Bad>(int)> bad;
  int calls = 0;
  RgbdFrame grab() override {
    ++calls;
    const double due = 100 + calls / 30.0;
    RgbdFrame f = makeEmptyFrame(smallCamera());
    f.depth(cv::Rect(70, 50, 8, 8)).setTo(1.0);
    f.stamp_s = due;
    const std::optional<Bad> b = bad ? bad(calls) : std::nullopt;
    if (!b) return last_ = f;
    switch (*b) {
      case Bad::Dropped: {
        RgbdFrame none;  // no images, stamped when it was due
        none.stamp_s = due;
        return none;
      }
      case Bad::Frozen:
        return last_;  // the last frame again, image and stamp
      case Bad::Late:
        f.stamp_s = due - 0.4;
        return f;
      case Bad::NanDepth:
        f.depth.setTo(std::numeric_limits<double>::quiet_NaN());
        return f;
      case Bad::ZeroDepth:
        f.depth.setTo(0.0);
        return f;
    }
    return f;
  }
  std::string name() const override { return "scripted"; }

 private:
  RgbdFrame last_;
};

constexpr double kFramePeriod_s = 1 / 30.0;

}  // namespace

TEST(GraspTaskWatchdog, NoValidFrameForWatchdogSecondsStopsTheArmWithinOneControlPeriod) {
  GraspTask task = makeTask();  // nothing detected: the task stays in Detect, the watchdog ends it
  const double watchdog_s = loadGraspConfig(kConfigs + "/grasp.yaml").watchdog_s;
  for (Bad b : kBad) {
    SCOPED_TRACE(why(b));
    Drivers d;
    ScriptedCamera camera;
    camera.bad = [b](int k) { return k > 30 ? std::optional(b) : std::nullopt; };  // 1 s good, then bad for ever
    std::vector<StepRecord> steps;
    int stops_when_logged = -1;
    task.on_step = [&](const StepRecord& s) {
      steps.push_back(s);
      if (s.watchdog_stop) stops_when_logged = d.arm.stops;
    };
    const GraspResult r = task.run(camera, d.arm, d.pan_tilt, d.referee);
    EXPECT_EQ(r.outcome, Outcome::WatchdogStop);
    EXPECT_STREQ(toString(r.outcome), "stopped by watchdog");
    EXPECT_NE(r.error.find("watchdog: no valid frame"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(why(b)), std::string::npos) << r.error;
    ASSERT_FALSE(steps.empty());
    const StepRecord& last = steps.back();
    EXPECT_TRUE(last.watchdog_stop) << "the run log's last step is the stop";
    EXPECT_EQ(stops_when_logged, 1) << "the arm was stopped in that step, before it was logged";
    EXPECT_GE(d.pan_tilt.stops, 1);
    const double last_valid = 29 * kFramePeriod_s;  // frame 30, the first one being t = 0
    EXPECT_NEAR(last.last_valid_frame_s, last_valid, 1e-9);
    EXPECT_NEAR(r.last_valid_frame_s, last_valid, 1e-9);
    EXPECT_NEAR(r.watchdog_stop_s, last.time_s, 1e-12);
    const double latency = last.time_s - (last_valid + watchdog_s);
    EXPECT_GE(latency, -1e-9) << "not before the watchdog's time";
    EXPECT_LT(latency, kFramePeriod_s) << "within one control period";
    EXPECT_EQ(last.frame_fault, why(b));
    // Every step without a valid frame was logged as such, timed by the clock that goes on.
    int invalid = 0;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      EXPECT_NEAR(steps[k].time_s, k * kFramePeriod_s, 1e-9) << "step " << k;
      invalid += !steps[k].frame_fault.empty();
      if (k < 30) {
        EXPECT_TRUE(steps[k].frame_fault.empty()) << "step " << k;
      }
    }
    EXPECT_EQ(invalid, r.invalid_frames);
    EXPECT_EQ(r.invalid_frames, int(steps.size()) - 30);
    const auto w = watchdogStopOf(steps, watchdog_s);
    ASSERT_TRUE(w);
    EXPECT_NEAR(w->period_s, kFramePeriod_s, 1e-9);
    EXPECT_LT(w->latency_periods, 1.0);
    EXPECT_GE(w->latency_periods, -1e-6);
  }
}

TEST(GraspTaskWatchdog, GapsShorterThanTheWatchdogDoNotStopTheArm) {
  GraspTask task = makeTask(2.0);  // the detection timeout ends it
  for (Bad b : kBad) {
    SCOPED_TRACE(why(b));
    Drivers d;
    ScriptedCamera camera;
    // Bad runs of 14 frames (0.47 s) with one good frame between: never 0.5 s without one.
    camera.bad = [b](int k) { return k % 15 != 0 ? std::optional(b) : std::nullopt; };
    const GraspResult r = task.run(camera, d.arm, d.pan_tilt, d.referee);
    EXPECT_EQ(r.outcome, Outcome::ObjectNotDetected) << r.error;
    EXPECT_EQ(d.arm.stops, 0);
    EXPECT_GT(r.invalid_frames, 50);
    EXPECT_GT(r.time_s, 2.0);
  }
}

TEST(GraspTaskWatchdog, NoValidFrameFromTheStartStopsAtTheWatchdogsTimeAndItIsConfigurable) {
  for (double watchdog_s : {0.2, 1.0}) {
    GraspTask task = [&] {
      GraspTaskInputs i;
      i.config = loadGraspConfig(kConfigs + "/grasp.yaml");
      i.config.watchdog_s = watchdog_s;
      i.robot = loadRobotModel(kConfigs + "/robot.yaml");
      i.object = loadObjectCatalog(kConfigs + "/objects.yaml").find("water_bottle");
      i.detector = loadDetectorParams(kConfigs + "/perception.yaml");
      ReferenceDatabase db;
      db.object = i.object.name;
      db.feature_params = i.detector.features;
      db.references.emplace_back();
      return GraspTask(i, std::move(db));
    }();
    Drivers d;
    ScriptedCamera camera;
    camera.bad = [](int) { return std::optional(Bad::Dropped); };
    const GraspResult r = task.run(camera, d.arm, d.pan_tilt, d.referee);
    EXPECT_EQ(r.outcome, Outcome::WatchdogStop);
    EXPECT_EQ(r.last_valid_frame_s, 0) << "none: the start";
    EXPECT_GE(r.watchdog_stop_s, watchdog_s - 1e-9);
    EXPECT_LT(r.watchdog_stop_s, watchdog_s + kFramePeriod_s);
    EXPECT_EQ(d.arm.stops, 1);
  }
}
