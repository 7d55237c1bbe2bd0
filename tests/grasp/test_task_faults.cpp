// The task loop on fake drivers (no simulator): whatever a driver or perception
// throws ends the task as Outcome::Error naming its source, with the arm and the
// pan-tilt stopped.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <new>
#include <vector>
#include <system_error>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/grasp/grasp_task.h"

using namespace vsgrasp;

namespace {
const std::string kConfigs = VSGRASP_CONFIG_DIR;

enum class Kind { VsgraspError, CvException, SystemError, BadAlloc, NotAnException };
const Kind kKinds[] = {Kind::VsgraspError, Kind::CvException, Kind::SystemError, Kind::BadAlloc, Kind::NotAnException};

[[noreturn]] void throwKind(Kind k) {
  switch (k) {
    case Kind::VsgraspError: throw Error("device gone");
    case Kind::CvException: throw cv::Exception(cv::Error::StsError, "device gone", "fake", "fake.cpp", 1);
    case Kind::SystemError: throw std::system_error(std::make_error_code(std::errc::io_error), "device gone");
    case Kind::BadAlloc: throw std::bad_alloc();
    case Kind::NotAnException: throw 42;
  }
  throw 0;
}
// What the error message carries of each kind.
const char* mark(Kind k) {
  switch (k) {
    case Kind::BadAlloc: return "bad_alloc";
    case Kind::NotAnException: return "unknown exception";
    default: return "device gone";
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

PinholeIntrinsics smallCamera() {
  PinholeIntrinsics k;
  k.width = 160, k.height = 120, k.fx = k.fy = 130, k.cx = 79.5, k.cy = 59.5;
  return k;
}

// Empty frames at 30 Hz; at call `corrupt_at` a frame whose depth does not match its colour.
class FakeCamera : public RgbdCamera {
 public:
  Trap trap;
  int corrupt_at = 0;
  RgbdFrame grab() override {
    trap.tick();
    RgbdFrame f = makeEmptyFrame(smallCamera());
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
                     LateMovingPanTilt::panAt(100 + 2 / 30.0)), 0.06);
}
