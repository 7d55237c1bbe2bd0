#include "vsgrasp/drivers/clock_mapped_pan_tilt.h"

#include <algorithm>

namespace vsgrasp {

PanTiltState ClockMappedPanTilt::state() const {
  PanTiltState s = inner_.state();
  if (!s.fault.empty()) return s;  // no measurement to stamp
  if (s.stamp_s == last_raw_s_) {
    s.stamp_s = last_mapped_s_;
    return s;
  }
  last_raw_s_ = s.stamp_s;
  last_mapped_s_ = std::max(last_mapped_s_, s.stamp_s + offset_s_());
  s.stamp_s = last_mapped_s_;
  return s;
}

}  // namespace vsgrasp
