#pragma once
// ROBOTIS Dynamixel Protocol 2.0 (e-manual, "Protocol 2.0"): packet framing,
// CRC-16, byte stuffing and a streaming decoder. No I/O here: SerialBus
// (serial_bus.h) and the simulated bus (servo_bus_simulator.h) both build on it.
//
// Packet: FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM... | CRC_L CRC_H
// LEN = stuffed parameter bytes + 3 (instruction and CRC). A status packet has
// INST 0x55 and its first parameter is the error byte.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vsgrasp::dynamixel {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kBroadcastId = 0xFE;
constexpr std::uint8_t kMaxId = 252;  // 253..255 are reserved or broadcast

enum class Instruction : std::uint8_t {
  kPing = 0x01,
  kRead = 0x02,
  kWrite = 0x03,
  kStatus = 0x55,
  kSyncRead = 0x82,
  kSyncWrite = 0x83,
};

// Error byte of a status packet: bit 7 = the servo has a hardware alert
// (read Hardware Error Status to learn which); bits 0..6 = the result of
// this instruction (0 = none, 1..7 below).
constexpr std::uint8_t kAlertBit = 0x80;
enum class ResultError : std::uint8_t {
  kNone = 0,
  kResultFail = 1,
  kInstruction = 2,
  kCrc = 3,
  kDataRange = 4,
  kDataLength = 5,
  kDataLimit = 6,
  kAccess = 7,
};
// "result fail", "instruction error", ..., "access error"; "result error N" when unknown.
std::string resultErrorName(std::uint8_t code);

// CRC-16 of the e-manual (polynomial 0x8005, initial value 0, no reflection,
// table-driven `update_crc`). `crc` continues a previous computation.
std::uint16_t updateCrc(std::uint16_t crc, const std::uint8_t* data, std::size_t n);
inline std::uint16_t crc16(const Bytes& b) { return updateCrc(0, b.data(), b.size()); }

// Byte stuffing of the instruction+parameter field: after every FF FF FD an
// extra FD, so that the header never appears inside a packet.
Bytes stuff(const Bytes& field);
Bytes unstuff(const Bytes& field);

// One decoded packet. `params` are unstuffed. For a status packet,
// params[0] is the error byte (see error(), data()).
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  Bytes params;

  bool isStatus() const { return instruction == static_cast<std::uint8_t>(Instruction::kStatus); }
  std::uint8_t error() const { return params.empty() ? 0 : params[0]; }
  bool alert() const { return (error() & kAlertBit) != 0; }
  std::uint8_t resultError() const { return error() & 0x7F; }
  Bytes data() const { return params.size() > 1 ? Bytes(params.begin() + 1, params.end()) : Bytes{}; }
};

// The wire bytes of a packet (header, stuffed field, LEN, CRC).
Bytes encode(std::uint8_t id, std::uint8_t instruction, const Bytes& params);
inline Bytes encode(const Packet& p) { return encode(p.id, p.instruction, p.params); }

// Instruction packets. Addresses and lengths are little-endian 16-bit.
Bytes pingPacket(std::uint8_t id);
Bytes readPacket(std::uint8_t id, std::uint16_t address, std::uint16_t length);
Bytes writePacket(std::uint8_t id, std::uint16_t address, const Bytes& data);
Bytes syncReadPacket(std::uint16_t address, std::uint16_t length, const std::vector<std::uint8_t>& ids);
struct SyncWriteItem {
  std::uint8_t id;
  Bytes data;  // exactly `length` bytes
};
// Throws vsgrasp::Error when an item's data is not `length` bytes.
Bytes syncWritePacket(std::uint16_t address, std::uint16_t length, const std::vector<SyncWriteItem>& items);
Bytes statusPacket(std::uint8_t id, std::uint8_t error, const Bytes& data);

// Little-endian helpers for control-table values.
Bytes le(std::uint32_t value, std::size_t size);
std::uint32_t fromLe(const std::uint8_t* p, std::size_t size);
inline std::uint32_t fromLe(const Bytes& b) { return fromLe(b.data(), b.size()); }

// Finds packets in a byte stream that may hold garbage, partial packets and
// corrupted ones. feed() appends bytes; next() returns one event at a time:
// a packet, a rejected candidate (with a reason: bad CRC, bad length), or
// kNeedMore. After a rejection the search resumes one byte after the
// rejected header, so a good packet that a corrupted one swallowed is still found.
class PacketDecoder {
 public:
  enum class Event { kNeedMore, kPacket, kRejected };
  // Parameter fields longer than this are taken as a corrupted LEN.
  static constexpr std::size_t kMaxLength = 1024;

  void feed(const std::uint8_t* data, std::size_t n);
  void feed(const Bytes& b) { feed(b.data(), b.size()); }
  Event next(Packet& packet, std::string& reason);
  void clear();
  std::size_t buffered() const { return buf_.size(); }
  std::size_t discardedBytes() const { return discarded_; }  // garbage skipped so far

 private:
  void drop(std::size_t n);
  Bytes buf_;
  std::size_t discarded_ = 0;
};

}  // namespace vsgrasp::dynamixel
