#pragma once
// A simulated Dynamixel X-series bus on a pseudo-terminal, for the tests and
// `vsgrasp bench dynamixel`: open port() as the serial device. A thread
// decodes the instruction packets written to it and answers Ping, Read,
// Write, Sync Read and Sync Write as the servos would (control_table.h), with
// a simple motion model: with the torque on, Present Position moves towards
// Goal Position at Profile Velocity (0 = at once), and Moving is 1 until it
// arrives. Faults can be injected: a corrupted or dropped reply, a hardware
// error (alert bit in every status, Hardware Error Status set, torque off,
// as a real servo does on e.g. an overload).
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vsgrasp/dynamixel/protocol.h"

namespace vsgrasp::dynamixel {

struct SimulatedServo {
  std::uint8_t id = 1;
  std::uint16_t model_number = 1020;  // XM430-W350
  std::int32_t position_tick = 2048;  // where it starts
};

struct ServoBusSimulatorOptions {
  // Nominal line rate: with model_wire_time, each packet takes 10 bit times
  // per byte (start, 8 data, stop) before the next can start, as on the real
  // half-duplex line; the pseudo-terminal itself is much faster.
  unsigned baud_bps = 1000000;
  bool model_wire_time = true;
  double return_delay_s = 0;  // X-series Return Delay Time (default 500 us on the servo; 0 is common on robots)
};

class ServoBusSimulator {
 public:
  // Throws vsgrasp::Error when the pseudo-terminal cannot be created or an ID repeats.
  explicit ServoBusSimulator(const std::vector<SimulatedServo>& servos, ServoBusSimulatorOptions options = {});
  ~ServoBusSimulator();  // stops the thread within ~20 ms
  ServoBusSimulator(const ServoBusSimulator&) = delete;
  ServoBusSimulator& operator=(const ServoBusSimulator&) = delete;

  const std::string& port() const { return slave_path_; }

  // Fault injection; each applies to the next status packets the bus sends.
  void corruptNextReply();      // flips one bit of the next reply (its CRC no longer matches)
  void dropNextReplies(int n);  // the next n replies are not sent
  void setHardwareError(std::uint8_t id, std::uint8_t bits);  // xseries::k*Error bits; 0 clears

  // The servos' control tables, as the simulation holds them.
  std::int32_t presentPosition(std::uint8_t id) const;
  std::int32_t goalPosition(std::uint8_t id) const;
  bool torqueEnabled(std::uint8_t id) const;
  std::uint32_t profileVelocity(std::uint8_t id) const;
  std::size_t instructionsReceived() const { return instructions_; }
  std::size_t rejectedPackets() const { return rejected_; }

 private:
  struct Servo;
  void run();
  void handle(const Packet& p, std::size_t wire_bytes);
  void reply(Servo& s, std::uint8_t result, const Bytes& data);
  void updateMotion(Servo& s, double now_s);
  std::uint8_t writeItem(Servo& s, std::uint16_t address, const Bytes& data);
  Servo* find(std::uint8_t id);
  const Servo& at(std::uint8_t id) const;
  void waitWire(std::size_t bytes);

  ServoBusSimulatorOptions options_;
  std::map<std::uint8_t, std::unique_ptr<Servo>> servos_;
  mutable std::mutex mutex_;
  int master_fd_ = -1, slave_fd_ = -1;
  std::string slave_path_;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> instructions_{0}, rejected_{0};
  int drop_replies_ = 0;
  bool corrupt_next_ = false;
  double wire_free_s_ = 0;  // when the simulated line is next idle
  std::thread thread_;
};

}  // namespace vsgrasp::dynamixel
