#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"

#include <algorithm>
#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/dynamixel/control_table.h"
#include "vsgrasp/dynamixel/serial_bus.h"

namespace vsgrasp::dynamixel {

namespace x = xseries;

namespace {

constexpr double kTicksPerRad = x::kTicksPerRevolution / (2 * M_PI);
// The rates an X-series servo can be set to (Baud Rate, address 8).
constexpr unsigned kBaudRates[] = {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000};

DynamixelAxisConfig readAxis(const ConfigNode& n) {
  DynamixelAxisConfig a;
  a.id = n.integer("id", 0, kMaxId);
  a.zero_tick = n.integer("zero_tick", 0, x::kTicksPerRevolution - 1);
  a.direction = n.integer("direction", -1, 1);
  if (a.direction == 0) n.fail("direction", "must be 1 or -1");
  a.min_rad = n.number("min_rad", -M_PI, M_PI);
  a.max_rad = n.number("max_rad", -M_PI, M_PI);
  if (!(a.min_rad < a.max_rad)) n.fail("max_rad", "must be greater than min_rad");
  // Position control mode covers one turn, ticks 0..4095: both limits must map inside it.
  const auto inOneTurn = [&](const char* key, double rad) {
    const std::int32_t t = radToTick(a, rad);
    if (t < 0 || t >= x::kTicksPerRevolution)
      n.fail(key, "maps to tick " + std::to_string(t) + ", outside 0.." + std::to_string(x::kTicksPerRevolution - 1) +
                      " (zero_tick " + std::to_string(a.zero_tick) + ", direction " + std::to_string(a.direction) +
                      ")");
  };
  inOneTurn("min_rad", a.min_rad);
  inOneTurn("max_rad", a.max_rad);
  n.rejectUnknownKeys();
  return a;
}

}  // namespace

DynamixelPanTiltConfig readDynamixelPanTiltConfig(const ConfigNode& root) {
  DynamixelPanTiltConfig c;
  c.port = root.text("port");
  if (c.port.empty()) root.fail("port", "must name the serial device");
  const int baud = root.integer("baud_bps", 9600, 4500000);
  if (std::find(std::begin(kBaudRates), std::end(kBaudRates), static_cast<unsigned>(baud)) == std::end(kBaudRates))
    root.fail("baud_bps", "must be one of 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000");
  c.baud_bps = static_cast<unsigned>(baud);
  c.timeout_s = root.number("timeout_s", 0.001, 1.0);
  c.retries = root.integer("retries", 0, 5);
  c.profile_velocity_rad_s = root.number("profile_velocity_rad_s", 0.03, 20.0);
  c.pan = readAxis(root.child("pan"));
  c.tilt = readAxis(root.child("tilt"));
  if (c.tilt.id == c.pan.id)
    root.child("tilt").fail("id", "must differ from pan.id (" + std::to_string(c.pan.id) + ")");
  root.rejectUnknownKeys();
  return c;
}

DynamixelPanTiltConfig loadDynamixelPanTiltConfig(const std::string& path) {
  return readDynamixelPanTiltConfig(ConfigNode::loadFile(path));
}

std::int32_t radToTick(const DynamixelAxisConfig& axis, double rad) {
  return axis.zero_tick + axis.direction * static_cast<std::int32_t>(std::lround(rad * kTicksPerRad));
}

double tickToRad(const DynamixelAxisConfig& axis, std::int32_t tick) {
  return axis.direction * (tick - axis.zero_tick) / kTicksPerRad;
}

std::uint32_t profileVelocityUnits(double rad_s) {
  const double rpm = std::abs(rad_s) * 60.0 / (2 * M_PI);
  return static_cast<std::uint32_t>(std::max(1L, std::lround(rpm / x::kProfileVelocityUnitRpm)));
}

// ---- DynamixelPanTilt --------------------------------------------------------

DynamixelPanTilt::DynamixelPanTilt(DynamixelPanTiltConfig config) : config_(std::move(config)) {
  state_.fault = name() + ": not configured";
}

DynamixelPanTilt::~DynamixelPanTilt() {
  try {
    if (lifecycle_ == Lifecycle::kActive) deactivate();
  } catch (const std::exception&) {  // torque may stay on; nothing to report to from here
  }
  cleanup();
}

std::string DynamixelPanTilt::name() const { return "pan-tilt " + config_.port; }

DynamixelPanTilt::Lifecycle DynamixelPanTilt::lifecycle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lifecycle_;
}

DynamixelPanTilt::Statistics DynamixelPanTilt::statistics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::string DynamixelPanTilt::servoName(int id) const {
  const char* axis = id == config_.pan.id ? "pan" : id == config_.tilt.id ? "tilt" : "unknown";
  return std::string(axis) + " servo (ID " + std::to_string(id) + ")";
}

std::string DynamixelPanTilt::faultOf(const BusError& e) const {
  return e.id() < 0 ? name() + ": " + e.detail() : name() + ": " + servoName(e.id()) + ": " + e.detail();
}

// Runs f, repeating it up to `retries` times after a timeout or a rejected
// reply (a lost or garbled packet); other errors and the last failure propagate.
template <class F>
auto DynamixelPanTilt::transaction(F&& f) const {
  ++stats_.transactions;
  for (int attempt = 0;; ++attempt) {
    try {
      return f();
    } catch (const BusError& e) {
      const bool transient = e.kind() == BusError::Kind::kTimeout || e.kind() == BusError::Kind::kCorrupt;
      if (!transient || attempt >= config_.retries) {
        ++stats_.failures;
        throw;
      }
      ++stats_.retries;
    }
  }
}

// A servo in alarm: which alarm, from its Hardware Error Status. Throws Error with the fault.
void DynamixelPanTilt::checkAlert(std::uint8_t id, bool alert) const {
  if (!alert) return;
  const Status s = transaction([&] { return bus_->read(id, x::kHardwareErrorStatus); });
  const auto bits = static_cast<std::uint8_t>(fromLe(s.packet.data()));
  throw Error(name() + ": " + servoName(id) + ": hardware error: " + x::hardwareErrorNames(bits));
}

void DynamixelPanTilt::configure() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ != Lifecycle::kUnconfigured) return;
  std::unique_ptr<SerialBus> bus;
  try {
    bus = std::make_unique<SerialBus>(config_.port, config_.baud_bps, config_.timeout_s);
  } catch (const BusError& e) {
    throw Error(faultOf(e));
  }
  bus_ = std::move(bus);
  try {
    for (const DynamixelAxisConfig* a : {&config_.pan, &config_.tilt}) {
      const auto id = static_cast<std::uint8_t>(a->id);
      const Status ping = transaction([&] { return bus_->ping(id); });
      checkAlert(id, ping.packet.alert());
      const Status mode = transaction([&] { return bus_->read(id, x::kOperatingMode); });
      const std::uint32_t m = fromLe(mode.packet.data());
      if (m != x::kPositionControlMode)
        throw Error(name() + ": " + servoName(id) + ": operating mode " + std::to_string(m) +
                    ", expected 3 (position control); set it with the torque off (e.g. Dynamixel Wizard)");
    }
  } catch (const BusError& e) {
    bus_.reset();
    throw Error(faultOf(e));
  } catch (...) {
    bus_.reset();
    throw;
  }
  lifecycle_ = Lifecycle::kInactive;
  state_.fault.clear();
}

void DynamixelPanTilt::writeGoals(const Eigen::Vector2d& pan_tilt_rad) {
  bus_->syncWrite(x::kGoalPosition, {{static_cast<std::uint8_t>(config_.pan.id),
                                      static_cast<std::uint32_t>(radToTick(config_.pan, pan_tilt_rad.x()))},
                                     {static_cast<std::uint8_t>(config_.tilt.id),
                                      static_cast<std::uint32_t>(radToTick(config_.tilt, pan_tilt_rad.y()))}});
}

void DynamixelPanTilt::readPresent() const {
  const std::vector<std::uint8_t> ids{static_cast<std::uint8_t>(config_.pan.id),
                                      static_cast<std::uint8_t>(config_.tilt.id)};
  const std::vector<Status> st = transaction([&] { return bus_->syncRead(x::kPresentPosition, ids); });
  const auto tick = [&](int i) { return static_cast<std::int32_t>(fromLe(st[i].packet.data())); };
  state_.measured = {tickToRad(config_.pan, tick(0)), tickToRad(config_.tilt, tick(1))};
  state_.stamp_s = std::max(st[0].stamp_s, st[1].stamp_s);  // the pair is complete at the later reply
  for (int i = 0; i < 2; ++i) checkAlert(ids[i], st[i].packet.alert());
}

void DynamixelPanTilt::activate() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ == Lifecycle::kUnconfigured) throw Error(name() + ": activate() before configure()");
  try {
    state_.fault.clear();
    const std::uint32_t pv = profileVelocityUnits(config_.profile_velocity_rad_s);
    for (const DynamixelAxisConfig* a : {&config_.pan, &config_.tilt}) {
      const auto id = static_cast<std::uint8_t>(a->id);
      const Status hw = transaction([&] { return bus_->read(id, x::kHardwareErrorStatus); });
      checkAlert(id, hw.packet.alert() || fromLe(hw.packet.data()) != 0);
      transaction([&] { return bus_->write(id, x::kProfileVelocity, pv); });
    }
    // Hold where it is: no jump to a stale goal when the torque comes on.
    readPresent();
    state_.commanded = state_.measured;
    for (const DynamixelAxisConfig* a : {&config_.pan, &config_.tilt}) {
      const auto id = static_cast<std::uint8_t>(a->id);
      const double rad = a == &config_.pan ? state_.measured.x() : state_.measured.y();
      transaction([&] { return bus_->write(id, x::kGoalPosition, static_cast<std::uint32_t>(radToTick(*a, rad))); });
      transaction([&] { return bus_->write(id, x::kTorqueEnable, 1); });
    }
  } catch (const BusError& e) {
    state_.fault = faultOf(e);
    throw Error(state_.fault);
  } catch (const Error& e) {
    state_.fault = e.what();
    throw;
  }
  lifecycle_ = Lifecycle::kActive;
}

void DynamixelPanTilt::deactivate() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ != Lifecycle::kActive) return;
  lifecycle_ = Lifecycle::kInactive;  // even if a servo does not answer: we no longer drive it
  std::string failed;
  for (const DynamixelAxisConfig* a : {&config_.pan, &config_.tilt}) {
    try {
      transaction([&] { return bus_->write(static_cast<std::uint8_t>(a->id), x::kTorqueEnable, 0); });
    } catch (const BusError& e) {
      failed += (failed.empty() ? "" : "; ") + faultOf(e);
    }
  }
  if (!failed.empty()) throw Error(failed + " (torque off failed)");
}

void DynamixelPanTilt::cleanup() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ == Lifecycle::kActive) return;  // deactivate first
  bus_.reset();
  lifecycle_ = Lifecycle::kUnconfigured;
  state_.fault = name() + ": not configured";
}

void DynamixelPanTilt::command(double pan_rad, double tilt_rad) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ != Lifecycle::kActive) throw Error(name() + ": command while not active (call activate())");
  if (!state_.fault.empty()) throw Error(state_.fault);
  if (!std::isfinite(pan_rad) || !std::isfinite(tilt_rad))
    throw Error(name() + ": command is not finite (pan " + std::to_string(pan_rad) + ", tilt " +
                std::to_string(tilt_rad) + " rad)");
  const Eigen::Vector2d q(std::clamp(pan_rad, config_.pan.min_rad, config_.pan.max_rad),
                          std::clamp(tilt_rad, config_.tilt.min_rad, config_.tilt.max_rad));
  try {
    writeGoals(q);
  } catch (const BusError& e) {
    state_.fault = faultOf(e);
    throw Error(state_.fault);
  }
  state_.commanded = q;
}

void DynamixelPanTilt::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ != Lifecycle::kActive || !state_.fault.empty()) return;
  try {
    readPresent();
    writeGoals(state_.measured);
    state_.commanded = state_.measured;
  } catch (const BusError& e) {
    state_.fault = faultOf(e);
  } catch (const Error& e) {
    state_.fault = e.what();
  }
}

PanTiltState DynamixelPanTilt::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (lifecycle_ == Lifecycle::kUnconfigured) return state_;
  try {
    readPresent();
  } catch (const BusError& e) {
    if (state_.fault.empty()) state_.fault = faultOf(e);  // the first fault is the one to report
  } catch (const Error& e) {
    if (state_.fault.empty()) state_.fault = e.what();
  }
  return state_;
}

}  // namespace vsgrasp::dynamixel
