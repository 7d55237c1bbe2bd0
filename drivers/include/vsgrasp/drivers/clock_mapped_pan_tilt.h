#pragma once
// A pan-tilt whose states are restamped onto another clock: a driver that stamps
// each reply on the steady clock when it arrives, used with frames that carry
// another clock's time (ROS time, which under /use_sim_time is the simulation's).
// The offset between the clocks is read at each state() (`offset_s()`: the
// frames' clock minus the driver's), so it follows a clock that steps or stands
// still. Stamps never go backwards, which PanTiltHistory requires: the same reply
// read again keeps the stamp it was given (the offset shrinks while a simulated
// clock stands still and the steady one runs on), and a newer reply is stamped
// no earlier than the one before it.
#include <functional>
#include <limits>
#include <string>

#include "vsgrasp/drivers/arm.h"

namespace vsgrasp {

class ClockMappedPanTilt : public PanTilt {
 public:
  ClockMappedPanTilt(PanTilt& inner, std::function<double()> offset_s)
      : inner_(inner), offset_s_(std::move(offset_s)) {}
  std::string name() const override { return inner_.name(); }
  void command(double pan_rad, double tilt_rad) override { inner_.command(pan_rad, tilt_rad); }
  void stop() override { inner_.stop(); }
  PanTiltState state() const override;

 private:
  PanTilt& inner_;
  std::function<double()> offset_s_;
  mutable double last_raw_s_ = -std::numeric_limits<double>::infinity();
  mutable double last_mapped_s_ = -std::numeric_limits<double>::infinity();
};

}  // namespace vsgrasp
