#pragma once
// A Dynamixel Protocol 2.0 bus on a serial port (U2D2, USB2Dynamixel or a
// pseudo-terminal): send an instruction packet, wait for status packets with
// a timeout, stamp them on receipt. One transaction at a time; not thread-safe
// (DynamixelPanTilt serialises its calls).
//
// Every error is a BusError whose message names the port and, for a
// transaction, the servo ID: "dynamixel bus /dev/ttyUSB0: servo ID 2: no
// status packet within 20 ms".
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/dynamixel/control_table.h"
#include "vsgrasp/dynamixel/protocol.h"

namespace vsgrasp::dynamixel {

class BusError : public Error {
 public:
  enum class Kind {
    kPort,     // cannot open, configure, read or write the port
    kTimeout,  // no status packet from the servo within the timeout
    kCorrupt,  // a status packet was rejected (CRC, length)
    kResult,   // the servo answered with a result error (bits 0..6 of its error byte)
  };
  // what() = where + detail; `where` names the port and the servo (SerialBus::where).
  BusError(Kind kind, int id, const std::string& where, const std::string& detail)
      : Error(where + detail), kind_(kind), id_(id), detail_(detail) {}
  Kind kind() const { return kind_; }
  int id() const { return id_; }                         // -1 when no servo is concerned
  const std::string& detail() const { return detail_; }  // the problem alone, e.g. "no status packet within 20 ms"

 private:
  Kind kind_;
  int id_;
  std::string detail_;
};

// A received status packet and when its last byte was read.
struct Status {
  Packet packet;
  double stamp_s = 0;  // steady clock (steadyNow_s())
};

// Seconds of std::chrono::steady_clock: the clock of the bus's stamps.
double steadyNow_s();

class SerialBus {
 public:
  // Opens `port` at `baud_bps`, 8N1, raw, no flow control. Throws BusError
  // (kPort) naming the port when it cannot be opened or set up.
  SerialBus(const std::string& port, unsigned baud_bps, double timeout_s);
  ~SerialBus();
  SerialBus(const SerialBus&) = delete;
  SerialBus& operator=(const SerialBus&) = delete;

  const std::string& port() const;
  double timeout_s() const;
  void setTimeout(double timeout_s);

  // Raw access: unread input is discarded before a packet is sent, so a
  // late reply to an earlier, failed transaction is never taken for this one.
  void send(const Bytes& packet);
  // The next status packet from `id` (packets from other IDs are skipped).
  // Throws BusError kTimeout / kCorrupt naming the servo. Does not look at
  // the error byte.
  Status receive(std::uint8_t id);

  // Transactions. Each throws BusError kResult when the servo reports a
  // result error; the hardware alert bit is left to the caller (Status::packet.alert()).
  Status ping(std::uint8_t id);
  Status read(std::uint8_t id, xseries::Item item);  // value: fromLe(status.packet.data())
  Status write(std::uint8_t id, xseries::Item item, std::uint32_t value);
  // One status per ID, in the order of `ids`.
  std::vector<Status> syncRead(xseries::Item item, const std::vector<std::uint8_t>& ids);
  // Broadcast: no status packets.
  void syncWrite(xseries::Item item, const std::vector<std::pair<std::uint8_t, std::uint32_t>>& values);

  // "dynamixel bus PORT: servo ID N: " (or without the servo when id < 0).
  std::string where(int id = -1) const;
  std::size_t rejectedPackets() const { return rejected_; }

 private:
  void checkResult(const Status& s) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t rejected_ = 0;
};

}  // namespace vsgrasp::dynamixel
