#include "vsgrasp/drivers/pan_tilt_history.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace vsgrasp {

PanTiltHistory::PanTiltHistory(double span_s) : span_s_(span_s) {
  if (!(span_s > 0) || !std::isfinite(span_s))
    throw Error("pan-tilt history: span must be positive, got " + std::to_string(span_s));
}

void PanTiltHistory::add(const PanTiltState& s) {
  if (!std::isfinite(s.stamp_s)) throw Error("pan-tilt history: sample without a finite stamp");
  if (!samples_.empty()) {
    if (s.stamp_s < samples_.back().stamp_s)
      throw Error("pan-tilt history: stamp " + std::to_string(s.stamp_s) + " s is older than the last sample's " +
                  std::to_string(samples_.back().stamp_s) + " s");
    if (s.stamp_s == samples_.back().stamp_s) {
      samples_.back().measured = s.measured;
      return;
    }
  }
  samples_.push_back({s.stamp_s, s.measured});
  // Drop what is older than the span, keeping two samples to interpolate with.
  while (samples_.size() > 2 && samples_[1].stamp_s < s.stamp_s - span_s_) samples_.pop_front();
}

Eigen::Vector2d PanTiltHistory::at(double t, bool* outside) const {
  if (samples_.empty()) throw Error("pan-tilt history: no measurement yet");
  if (outside) *outside = false;
  if (t <= samples_.front().stamp_s) {
    if (outside) *outside = t < samples_.front().stamp_s;
    return samples_.front().measured;
  }
  if (t >= samples_.back().stamp_s) {
    if (outside) *outside = t > samples_.back().stamp_s;
    return samples_.back().measured;
  }
  const auto hi =
      std::upper_bound(samples_.begin(), samples_.end(), t, [](double v, const Sample& s) { return v < s.stamp_s; });
  const auto lo = hi - 1;
  const double w = (t - lo->stamp_s) / (hi->stamp_s - lo->stamp_s);
  return (1 - w) * lo->measured + w * hi->measured;
}

}  // namespace vsgrasp
