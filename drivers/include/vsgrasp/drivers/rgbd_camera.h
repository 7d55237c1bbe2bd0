#pragma once
// Driver interfaces. The control code sees only these; the simulation, the
// recorded datasets and real devices implement them.
#include <memory>
#include <string>

#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

class RgbdCamera {
 public:
  virtual ~RgbdCamera() = default;
  // The next registered frame (stamp, intrinsics, camera pose if known).
  // Throws vsgrasp::Error naming the device when none arrives in time or the
  // device fails; never blocks forever. A frame without images (color and depth
  // empty), stamped when it was due, is a period that passed without one (a lost
  // frame, not a fault: the controller's watchdog decides; see grasp/fault_injection.h).
  virtual RgbdFrame grab() = 0;
  virtual std::string name() const = 0;
};

// A recorded dataset played back as a camera; grab() past the end is an error.
class DatasetCamera : public RgbdCamera {
 public:
  explicit DatasetCamera(const std::string& path, const FrameSourceOptions& options = {});
  RgbdFrame grab() override;
  std::string name() const override { return source_->describe(); }
  bool finished() const { return finished_; }

 private:
  std::string path_;
  std::unique_ptr<FrameSource> source_;
  bool finished_ = false;
};

// Asus Xtion PRO LIVE / Kinect through PCL's OpenNI2Grabber. The constructor
// throws vsgrasp::Error ("no OpenNI2 device ...") when no device is plugged in.
class OpenNI2Camera : public RgbdCamera {
 public:
  explicit OpenNI2Camera(const std::string& device_id = "", double timeout_s = 2.0);
  ~OpenNI2Camera() override;
  RgbdFrame grab() override;
  std::string name() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
