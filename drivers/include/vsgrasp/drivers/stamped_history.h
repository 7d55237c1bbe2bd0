#pragma once
// A measured quantity over the last moments, so that a frame is paired with its value at
// the frame's exposure, not at the moment the controller happens to read it (the mount's
// pose: PanTiltHistory; the arm's estimated pose: ArmPoseHistory).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

inline Eigen::Vector2d interpolate(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double w) {
  return (1 - w) * a + w * b;
}
// Position linearly, orientation along the shortest turn (slerp).
inline Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double w) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(a.linear()).slerp(w, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  out.translation() = (1 - w) * a.translation() + w * b.translation();
  return out;
}

template <class T>
class StampedHistory {
 public:
  // Keeps the samples of the last `span_s` seconds (at least two); `what` names it in errors.
  StampedHistory(double span_s, std::string what) : span_s_(span_s), what_(std::move(what)) {
    if (!(span_s > 0) || !std::isfinite(span_s))
      throw Error(what_ + " history: span must be positive, got " + std::to_string(span_s));
  }
  // Stamps must not decrease (throws naming both stamps); a sample with the newest stamp replaces it.
  void add(double stamp_s, const T& value) {
    if (!std::isfinite(stamp_s)) throw Error(what_ + " history: sample without a finite stamp");
    if (!samples_.empty()) {
      if (stamp_s < samples_.back().stamp_s)
        throw Error(what_ + " history: stamp " + std::to_string(stamp_s) + " s is older than the last sample's " +
                    std::to_string(samples_.back().stamp_s) + " s");
      if (stamp_s == samples_.back().stamp_s) {
        samples_.back().value = value;
        return;
      }
    }
    samples_.push_back({stamp_s, value});
    // Drop what is older than the span, keeping two samples to interpolate with.
    while (samples_.size() > 2 && samples_[1].stamp_s < stamp_s - span_s_) samples_.pop_front();
  }
  // The value at `stamp_s`: interpolated between the samples around it; outside the kept
  // span, the nearest sample, with *outside set. Throws when empty.
  T at(double t, bool* outside = nullptr) const {
    if (samples_.empty()) throw Error(what_ + " history: no measurement yet");
    if (outside) *outside = false;
    if (t <= samples_.front().stamp_s) {
      if (outside) *outside = t < samples_.front().stamp_s;
      return samples_.front().value;
    }
    if (t >= samples_.back().stamp_s) {
      if (outside) *outside = t > samples_.back().stamp_s;
      return samples_.back().value;
    }
    const auto hi =
        std::upper_bound(samples_.begin(), samples_.end(), t, [](double v, const Sample& s) { return v < s.stamp_s; });
    const auto lo = hi - 1;
    return interpolate(lo->value, hi->value, (t - lo->stamp_s) / (hi->stamp_s - lo->stamp_s));
  }
  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  void clear() { samples_.clear(); }

 private:
  struct Sample {
    double stamp_s;
    T value;
  };
  double span_s_;
  std::string what_;
  std::deque<Sample> samples_;
};

// The controller's estimate of the gripper pose (ArmState::estimated_pose) over time: the
// finger spaces and the servo's offset pair a frame with where the arm was at its exposure.
class ArmPoseHistory : public StampedHistory<Eigen::Isometry3d> {
 public:
  explicit ArmPoseHistory(double span_s = 2.0) : StampedHistory(span_s, "arm pose") {}
};

}  // namespace vsgrasp
