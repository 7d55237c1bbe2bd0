#pragma once
// Fault injection for tests: wrappers of any driver that die on cue. They sit
// between the simulated drivers and the task (SimTrialOptions::decorate_drivers),
// so production trials carry no test code.
#include <optional>
#include <string>
#include <vector>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/rgbd_camera.h"

namespace vsgrasp::test {

// Delivers frames until `die_after_s` after its first one, then throws as a camera whose device stopped.
class DyingCamera : public RgbdCamera {
 public:
  DyingCamera(RgbdCamera& inner, double die_after_s) : inner_(inner), die_after_s_(die_after_s) {}
  RgbdFrame grab() override {
    RgbdFrame f = inner_.grab();
    if (!t0_) t0_ = f.stamp_s;
    if (f.stamp_s - *t0_ > die_after_s_) throw Error("no frame within 1 s (device stopped delivering)");
    return f;
  }
  std::string name() const override { return inner_.name(); }

 private:
  RgbdCamera& inner_;
  double die_after_s_;
  std::optional<double> t0_;
};

// Passes commands on until the arm's clock passes `fail_after_s`, then rejects them; records stop().
class FailingArm : public Arm {
 public:
  FailingArm(Arm& inner, double fail_after_s) : inner_(inner), fail_after_s_(fail_after_s) {}
  std::string name() const override { return inner_.name(); }
  int joints() const override { return inner_.joints(); }
  void commandJoints(const JointVector& q) override { check(), inner_.commandJoints(q); }
  void commandPose(const Eigen::Isometry3d& T) override { check(), inner_.commandPose(T); }
  void commandGripper(double w) override { check(), inner_.commandGripper(w); }
  void stop() override { inner_.stop(), stopped_ = true; }
  ArmState state() const override { return inner_.state(); }
  bool stopped() const { return stopped_; }

 private:
  void check() {
    if (inner_.state().stamp_s > fail_after_s_) throw Error("arm: command rejected (controller fault)");
  }
  Arm& inner_;
  double fail_after_s_;
  bool stopped_ = false;
};

// Passes everything on and records the poses that reached the arm, and stop().
class RecordingArm : public Arm {
 public:
  explicit RecordingArm(Arm& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  int joints() const override { return inner_.joints(); }
  void commandJoints(const JointVector& q) override { inner_.commandJoints(q); }
  void commandPose(const Eigen::Isometry3d& T) override { inner_.commandPose(T), poses.push_back(T); }
  void commandGripper(double w) override { inner_.commandGripper(w); }
  void stop() override { inner_.stop(), ++stops; }
  ArmState state() const override { return inner_.state(); }
  std::vector<Eigen::Isometry3d> poses;  // accepted by the arm
  int stops = 0;

 private:
  Arm& inner_;
};

// Records stop() of a pan-tilt.
class WatchedPanTilt : public PanTilt {
 public:
  explicit WatchedPanTilt(PanTilt& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  void command(double pan, double tilt) override { inner_.command(pan, tilt); }
  void stop() override { inner_.stop(), stopped_ = true; }
  PanTiltState state() const override { return inner_.state(); }
  bool stopped() const { return stopped_; }

 private:
  PanTilt& inner_;
  bool stopped_ = false;
};

}  // namespace vsgrasp::test
