#pragma once
// The pan-tilt mount on two Dynamixel X-series servos in position control
// mode, on one Protocol 2.0 bus (configs/pan_tilt_dynamixel.yaml).
//
// Lifecycle, as ROS 2's hardware_interface: configure() opens the port and
// pings both servos; activate() sets the profile velocity, holds the present
// position and turns the torque on; deactivate() turns it off; cleanup()
// closes the port. command() is one Sync Write of both goal positions,
// state() one Sync Read of both present positions, stamped on receipt
// (steady clock, steadyNow_s()).
//
// Faults. A status with the hardware alert bit makes the driver read the
// servo's Hardware Error Status and report "pan-tilt PORT: tilt servo (ID 2):
// hardware error: overload". A transaction without a valid reply (timeout,
// CRC) is retried `retries` times at once; when every attempt fails, the fault
// names the servo and the problem. A fault latches (state().fault stays set,
// command() throws it) until activate() succeeds again: the controller stops
// on it, and a servo in alarm stays off until it is rebooted anyway.
// A Sync Write has no reply: a dead bus shows at the next state().
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "vsgrasp/drivers/arm.h"

namespace vsgrasp {
class ConfigNode;
}

namespace vsgrasp::dynamixel {

class SerialBus;
class BusError;

struct DynamixelAxisConfig {
  int id = 1;            // servo ID, 0..252
  int zero_tick = 2048;  // Present Position at 0 rad
  int direction = 1;     // +1: rad grow with ticks, -1: opposite
  double min_rad = -1.57, max_rad = 1.57;
};

struct DynamixelPanTiltConfig {
  std::string port = "/dev/ttyUSB0";
  unsigned baud_bps = 1000000;
  double timeout_s = 0.02;  // wait for one status packet
  int retries = 1;          // extra attempts of a transaction without a valid reply
  double profile_velocity_rad_s = 2.0;
  DynamixelAxisConfig pan{1, 2048, 1, -1.57, 1.57};
  DynamixelAxisConfig tilt{2, 2048, 1, -0.50, 1.30};
};

// Reads the file / node of configs/pan_tilt_dynamixel.yaml: every field
// required and range-checked, unknown keys rejected; errors name the file and field.
DynamixelPanTiltConfig loadDynamixelPanTiltConfig(const std::string& path);
DynamixelPanTiltConfig readDynamixelPanTiltConfig(const ConfigNode& root);

// The ticks <-> radians mapping (4096 ticks per revolution).
std::int32_t radToTick(const DynamixelAxisConfig& axis, double rad);
double tickToRad(const DynamixelAxisConfig& axis, std::int32_t tick);
// rad/s in the X-series Profile Velocity unit (0.229 rpm), at least 1 (0 would mean unlimited).
std::uint32_t profileVelocityUnits(double rad_s);

class DynamixelPanTilt : public PanTilt {
 public:
  enum class Lifecycle { kUnconfigured, kInactive, kActive };

  explicit DynamixelPanTilt(DynamixelPanTiltConfig config);
  ~DynamixelPanTilt() override;  // deactivate() and cleanup(), errors ignored
  DynamixelPanTilt(const DynamixelPanTilt&) = delete;
  DynamixelPanTilt& operator=(const DynamixelPanTilt&) = delete;

  // Each throws vsgrasp::Error naming the device and the servo; on failure
  // the driver stays in the lifecycle state it was in.
  void configure();
  void activate();
  void deactivate();
  void cleanup();
  Lifecycle lifecycle() const;

  std::string name() const override;  // "pan-tilt PORT"
  // Clipped to the limits; one Sync Write. Throws vsgrasp::Error when not
  // active or after a fault (the fault's message).
  void command(double pan_rad, double tilt_rad) override;
  // Holds the present position (goal = present); never throws, sets the fault on failure.
  void stop() override;
  // Sync Read of both servos. Before configure(), and when the bus fails,
  // `fault` says so and `measured` is the last good reading.
  PanTiltState state() const override;

  const DynamixelPanTiltConfig& config() const { return config_; }
  struct Statistics {
    std::size_t transactions = 0;  // with a reply expected
    std::size_t retries = 0;       // attempts repeated after a timeout or a rejected reply
    std::size_t failures = 0;      // transactions that failed every attempt
  };
  Statistics statistics() const;

 private:
  template <class F>
  auto transaction(F&& f) const;
  std::string servoName(int id) const;  // "tilt servo (ID 2)"
  std::string faultOf(const BusError& e) const;
  void checkAlert(std::uint8_t id, bool alert) const;
  void readPresent() const;
  void writeGoals(const Eigen::Vector2d& pan_tilt_rad);  // one Sync Write of both goal positions (rad)

  DynamixelPanTiltConfig config_;
  mutable std::mutex mutex_;
  mutable std::unique_ptr<SerialBus> bus_;
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  mutable PanTiltState state_;
  mutable Statistics stats_;
};

}  // namespace vsgrasp::dynamixel
