#pragma once
// The mount's measured pose over the last moments, so that a frame is paired
// with where the camera was when the frame was exposed. Reading the mount
// after grab() instead is one frame period late: 33 ms at 2 rad/s is 6 cm at 1 m.
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/stamped_history.h"

namespace vsgrasp {

class PanTiltHistory {
 public:
  // Keeps the samples of the last `span_s` seconds (at least two).
  explicit PanTiltHistory(double span_s = 2.0) : h_(span_s, "pan-tilt") {}
  // Adds a measurement. Stamps must not decrease (throws naming both stamps);
  // a sample with the newest stamp replaces it.
  void add(const PanTiltState& s) { h_.add(s.stamp_s, s.measured); }
  // Measured pan/tilt at `stamp_s`: linear between the samples around it;
  // outside the kept span, the nearest sample, with *outside set. Throws when empty.
  Eigen::Vector2d at(double stamp_s, bool* outside = nullptr) const { return h_.at(stamp_s, outside); }
  bool empty() const { return h_.empty(); }
  std::size_t size() const { return h_.size(); }
  void clear() { h_.clear(); }

 private:
  StampedHistory<Eigen::Vector2d> h_;
};

}  // namespace vsgrasp
