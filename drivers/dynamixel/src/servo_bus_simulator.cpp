#include "vsgrasp/dynamixel/servo_bus_simulator.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/dynamixel/control_table.h"
#include "vsgrasp/dynamixel/serial_bus.h"  // steadyNow_s

namespace vsgrasp::dynamixel {

namespace x = xseries;

struct ServoBusSimulator::Servo {
  std::uint8_t id = 0;
  std::array<std::uint8_t, x::kTableSize> table{};
  double position_tick = 0;  // continuous; Present Position is its rounding
  double updated_s = 0;

  std::uint32_t get(x::Item i) const { return fromLe(table.data() + i.address, i.size); }
  void set(x::Item i, std::uint32_t v) {
    const Bytes b = le(v, i.size);
    std::copy(b.begin(), b.end(), table.begin() + i.address);
  }
};

namespace {
[[noreturn]] void failErrno(const std::string& what) {
  throw Error("servo bus simulator: " + what + ": " + std::strerror(errno));
}
}  // namespace

ServoBusSimulator::ServoBusSimulator(const std::vector<SimulatedServo>& servos, ServoBusSimulatorOptions options)
    : options_(options) {
  const double now = steadyNow_s();
  for (const SimulatedServo& c : servos) {
    if (c.id > kMaxId) throw Error("servo bus simulator: ID " + std::to_string(c.id) + " is not a servo ID (0..252)");
    if (servos_.count(c.id)) throw Error("servo bus simulator: ID " + std::to_string(c.id) + " given twice");
    auto s = std::make_unique<Servo>();
    s->id = c.id;
    s->set(x::kModelNumber, c.model_number);
    s->set(x::kFirmwareVersion, 46);
    s->set(x::kId, c.id);
    s->set(x::kBaudRate, 3);  // 1 Mbps
    s->set(x::kOperatingMode, x::kPositionControlMode);
    s->set(x::kGoalPosition, static_cast<std::uint32_t>(c.position_tick));
    s->set(x::kPresentPosition, static_cast<std::uint32_t>(c.position_tick));
    s->position_tick = c.position_tick;
    s->updated_s = now;
    servos_[c.id] = std::move(s);
  }

  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master_fd_ < 0) failErrno("posix_openpt");
  if (::grantpt(master_fd_) != 0 || ::unlockpt(master_fd_) != 0) {
    ::close(master_fd_);
    failErrno("grantpt/unlockpt");
  }
  char name[128];
  if (::ptsname_r(master_fd_, name, sizeof name) != 0) {
    ::close(master_fd_);
    failErrno("ptsname_r");
  }
  slave_path_ = name;
  // Raw mode on the slave before the driver opens it: with the default echo
  // the servos would read their own replies. Holding the slave open keeps the
  // master readable while the driver closes and reopens the port.
  slave_fd_ = ::open(name, O_RDWR | O_NOCTTY);
  if (slave_fd_ < 0) {
    ::close(master_fd_);
    failErrno("open " + slave_path_);
  }
  termios tio{};
  ::tcgetattr(slave_fd_, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave_fd_, TCSANOW, &tio);
  // Non-blocking writes: a reply nobody reads is lost, as on a real line,
  // instead of blocking the thread (and the destructor) on a full buffer.
  ::fcntl(master_fd_, F_SETFL, ::fcntl(master_fd_, F_GETFL) | O_NONBLOCK);
  thread_ = std::thread([this] { run(); });
}

ServoBusSimulator::~ServoBusSimulator() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  ::close(slave_fd_);
  ::close(master_fd_);
}

void ServoBusSimulator::corruptNextReply() {
  std::lock_guard<std::mutex> lock(mutex_);
  corrupt_next_ = true;
}

void ServoBusSimulator::dropNextReplies(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  drop_replies_ = std::max(0, n);
}

void ServoBusSimulator::setHardwareError(std::uint8_t id, std::uint8_t bits) {
  std::lock_guard<std::mutex> lock(mutex_);
  Servo* s = find(id);
  if (!s) throw Error("servo bus simulator: no servo with ID " + std::to_string(id));
  updateMotion(*s, steadyNow_s());
  s->set(x::kHardwareErrorStatus, bits);
  if (bits) s->set(x::kTorqueEnable, 0);  // the servo's shutdown: torque off until reboot
}

ServoBusSimulator::Servo* ServoBusSimulator::find(std::uint8_t id) {
  auto it = servos_.find(id);
  return it == servos_.end() ? nullptr : it->second.get();
}

const ServoBusSimulator::Servo& ServoBusSimulator::at(std::uint8_t id) const {
  auto it = servos_.find(id);
  if (it == servos_.end()) throw Error("servo bus simulator: no servo with ID " + std::to_string(id));
  return *it->second;
}

std::int32_t ServoBusSimulator::presentPosition(std::uint8_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto* self = const_cast<ServoBusSimulator*>(this);
  Servo& s = const_cast<Servo&>(at(id));
  self->updateMotion(s, steadyNow_s());
  return static_cast<std::int32_t>(s.get(x::kPresentPosition));
}
std::int32_t ServoBusSimulator::goalPosition(std::uint8_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<std::int32_t>(at(id).get(x::kGoalPosition));
}
bool ServoBusSimulator::torqueEnabled(std::uint8_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return at(id).get(x::kTorqueEnable) != 0;
}
std::uint32_t ServoBusSimulator::profileVelocity(std::uint8_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return at(id).get(x::kProfileVelocity);
}

void ServoBusSimulator::updateMotion(Servo& s, double now_s) {
  const double dt = std::max(0.0, now_s - s.updated_s);
  s.updated_s = now_s;
  const double goal = static_cast<std::int32_t>(s.get(x::kGoalPosition));
  if (s.get(x::kTorqueEnable) && s.get(x::kHardwareErrorStatus) == 0) {
    const std::uint32_t pv = s.get(x::kProfileVelocity);
    const double ticks_per_s = pv * x::kProfileVelocityUnitRpm / 60.0 * x::kTicksPerRevolution;
    const double err = goal - s.position_tick;
    const double step = pv == 0 ? std::abs(err) : std::min(std::abs(err), ticks_per_s * dt);
    s.position_tick += std::copysign(step, err);
  }
  const auto present = static_cast<std::int32_t>(std::lround(s.position_tick));
  s.set(x::kPresentPosition, static_cast<std::uint32_t>(present));
  // Moving: the profile is still under way (torque on and not at the goal).
  s.set(x::kMoving, s.get(x::kTorqueEnable) && s.get(x::kHardwareErrorStatus) == 0 && present != goal ? 1 : 0);
}

void ServoBusSimulator::waitWire(std::size_t bytes) {
  if (!options_.model_wire_time) return;
  const double now = steadyNow_s();
  wire_free_s_ = std::max(wire_free_s_, now) + 10.0 * static_cast<double>(bytes) / options_.baud_bps;
  const double wait = wire_free_s_ - now;
  if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
}

void ServoBusSimulator::reply(Servo& s, std::uint8_t result, const Bytes& data) {
  const std::uint8_t alert = s.get(x::kHardwareErrorStatus) ? kAlertBit : 0;
  Bytes packet = statusPacket(s.id, static_cast<std::uint8_t>(result | alert), data);
  if (options_.return_delay_s > 0) wire_free_s_ = std::max(wire_free_s_, steadyNow_s()) + options_.return_delay_s;
  waitWire(packet.size());
  if (drop_replies_ > 0) {
    --drop_replies_;
    return;
  }
  if (corrupt_next_) {
    corrupt_next_ = false;
    packet[packet.size() - 3] ^= 0x01;  // the last byte before the CRC
  }
  std::size_t off = 0;
  while (off < packet.size()) {
    const ssize_t n = ::write(master_fd_, packet.data() + off, packet.size() - off);
    if (n <= 0) return;  // nobody reads (EAGAIN) or the line is gone: the reply is lost
    off += static_cast<std::size_t>(n);
  }
}

// Result error of a write into the table, or 0 after writing.
std::uint8_t ServoBusSimulator::writeItem(Servo& s, std::uint16_t address, const Bytes& data) {
  const std::size_t end = address + data.size();
  if (data.empty() || end > x::kTableSize) return static_cast<std::uint8_t>(ResultError::kDataRange);
  const bool eeprom = address < x::kFirstRamAddress;
  const bool read_only =
      (address <= x::kHardwareErrorStatus.address && end > x::kHardwareErrorStatus.address) || end > x::kMoving.address;
  if ((eeprom && s.get(x::kTorqueEnable)) || read_only) return static_cast<std::uint8_t>(ResultError::kAccess);
  const bool torque_on = address <= x::kTorqueEnable.address && end > x::kTorqueEnable.address &&
                         data[x::kTorqueEnable.address - address] != 0;
  if (torque_on && s.get(x::kHardwareErrorStatus)) return static_cast<std::uint8_t>(ResultError::kResultFail);
  std::copy(data.begin(), data.end(), s.table.begin() + address);
  return 0;
}

void ServoBusSimulator::handle(const Packet& p, std::size_t wire_bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++instructions_;
  waitWire(wire_bytes);
  const double now = steadyNow_s();
  for (auto& [id, s] : servos_) updateMotion(*s, now);
  const auto u16 = [&](std::size_t i) { return static_cast<std::uint16_t>(fromLe(p.params.data() + i, 2)); };

  switch (static_cast<Instruction>(p.instruction)) {
    case Instruction::kPing: {
      for (auto& [id, s] : servos_) {
        if (p.id != kBroadcastId && p.id != id) continue;
        Bytes data = le(s->get(x::kModelNumber), 2);
        data.push_back(static_cast<std::uint8_t>(s->get(x::kFirmwareVersion)));
        reply(*s, 0, data);
      }
      return;
    }
    case Instruction::kRead: {
      Servo* s = find(p.id);
      if (!s) return;
      if (p.params.size() != 4) return reply(*s, static_cast<std::uint8_t>(ResultError::kDataLength), {});
      const std::uint16_t a = u16(0), n = u16(2);
      if (n == 0 || a + n > x::kTableSize) return reply(*s, static_cast<std::uint8_t>(ResultError::kDataRange), {});
      return reply(*s, 0, Bytes(s->table.begin() + a, s->table.begin() + a + n));
    }
    case Instruction::kWrite: {
      Servo* s = find(p.id);
      if (!s) return;
      if (p.params.size() < 3) return reply(*s, static_cast<std::uint8_t>(ResultError::kDataLength), {});
      return reply(*s, writeItem(*s, u16(0), Bytes(p.params.begin() + 2, p.params.end())), {});
    }
    case Instruction::kSyncRead: {
      if (p.id != kBroadcastId || p.params.size() < 5) return;
      const std::uint16_t a = u16(0), n = u16(2);
      for (std::size_t i = 4; i < p.params.size(); ++i) {
        Servo* s = find(p.params[i]);
        if (!s) continue;  // a missing servo: the caller times out on it
        if (n == 0 || a + n > x::kTableSize) {
          reply(*s, static_cast<std::uint8_t>(ResultError::kDataRange), {});
          continue;
        }
        reply(*s, 0, Bytes(s->table.begin() + a, s->table.begin() + a + n));
      }
      return;
    }
    case Instruction::kSyncWrite: {
      if (p.id != kBroadcastId || p.params.size() < 4) return;
      const std::uint16_t a = u16(0), n = u16(2);
      if (n == 0) return;
      for (std::size_t i = 4; i + 1 + n <= p.params.size(); i += 1 + n) {
        Servo* s = find(p.params[i]);
        if (s)
          writeItem(*s, a, Bytes(p.params.begin() + i + 1, p.params.begin() + i + 1 + n));  // no status to report in
      }
      return;
    }
    default: {
      Servo* s = p.id == kBroadcastId ? nullptr : find(p.id);
      if (s) reply(*s, static_cast<std::uint8_t>(ResultError::kInstruction), {});
      return;
    }
  }
}

void ServoBusSimulator::run() {
  PacketDecoder decoder;
  std::array<std::uint8_t, 512> buf{};
  while (!stop_) {
    pollfd pfd{master_fd_, POLLIN, 0};
    const int r = ::poll(&pfd, 1, 20);  // short: the destructor waits at most this long
    if (r <= 0 || !(pfd.revents & POLLIN)) {
      // POLLHUP without data: no one has the slave open besides us; keep waiting.
      if (r > 0 && (pfd.revents & (POLLHUP | POLLERR)) && !(pfd.revents & POLLIN))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    const ssize_t n = ::read(master_fd_, buf.data(), buf.size());
    if (n <= 0) continue;
    decoder.feed(buf.data(), static_cast<std::size_t>(n));
    for (;;) {
      Packet p;
      std::string reason;
      const std::size_t before = decoder.buffered();
      const PacketDecoder::Event ev = decoder.next(p, reason);
      if (ev == PacketDecoder::Event::kNeedMore) break;
      if (ev == PacketDecoder::Event::kRejected) {
        ++rejected_;  // a real servo ignores a packet it cannot check
        continue;
      }
      if (!p.isStatus()) handle(p, before - decoder.buffered());
    }
  }
}

}  // namespace vsgrasp::dynamixel
