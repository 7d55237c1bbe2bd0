#include "vsgrasp/dynamixel/protocol.h"

#include <array>
#include <cstdio>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp::dynamixel {

namespace {

constexpr std::uint8_t kHeader[4] = {0xFF, 0xFF, 0xFD, 0x00};

// The e-manual lists the 256 entries; they are the CRC of each byte value
// shifted in MSB first through x^16 + x^15 + x^2 + 1, so we compute them.
constexpr std::array<std::uint16_t, 256> makeCrcTable() {
  std::array<std::uint16_t, 256> t{};
  for (int i = 0; i < 256; ++i) {
    std::uint16_t c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b) c = static_cast<std::uint16_t>((c & 0x8000) ? (c << 1) ^ 0x8005 : (c << 1));
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint16_t, 256> kCrcTable = makeCrcTable();
static_assert(kCrcTable[1] == 0x8005 && kCrcTable[255] == 0x0202, "CRC table as in the e-manual");

std::string hex(unsigned v, int digits) {
  char s[16];
  std::snprintf(s, sizeof s, "0x%0*X", digits, v);
  return s;
}

}  // namespace

std::string resultErrorName(std::uint8_t code) {
  switch (code) {
    case 0:
      return "no error";
    case 1:
      return "result fail";
    case 2:
      return "instruction error";
    case 3:
      return "CRC error";
    case 4:
      return "data range error";
    case 5:
      return "data length error";
    case 6:
      return "data limit error";
    case 7:
      return "access error";
    default:
      return "result error " + std::to_string(code);
  }
}

std::uint16_t updateCrc(std::uint16_t crc, const std::uint8_t* data, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint8_t i = static_cast<std::uint8_t>(((crc >> 8) ^ data[j]) & 0xFF);
    crc = static_cast<std::uint16_t>((crc << 8) ^ kCrcTable[i]);
  }
  return crc;
}

Bytes stuff(const Bytes& field) {
  Bytes out;
  out.reserve(field.size() + field.size() / 3 + 1);
  for (std::size_t i = 0; i < field.size(); ++i) {
    out.push_back(field[i]);
    if (i >= 2 && field[i - 2] == 0xFF && field[i - 1] == 0xFF && field[i] == 0xFD) out.push_back(0xFD);
  }
  return out;
}

Bytes unstuff(const Bytes& field) {
  Bytes out;
  out.reserve(field.size());
  bool skip_next = false;  // the byte after an FF FF FD of the original is the inserted FD
  for (const std::uint8_t b : field) {
    if (skip_next) {
      skip_next = false;
      if (b == 0xFD) continue;
    }
    out.push_back(b);
    const std::size_t n = out.size();
    if (n >= 3 && out[n - 3] == 0xFF && out[n - 2] == 0xFF && out[n - 1] == 0xFD) skip_next = true;
  }
  return out;
}

Bytes encode(std::uint8_t id, std::uint8_t instruction, const Bytes& params) {
  Bytes field;
  field.reserve(params.size() + 1);
  field.push_back(instruction);
  field.insert(field.end(), params.begin(), params.end());
  const Bytes stuffed = stuff(field);
  const std::size_t len = stuffed.size() + 2;  // + CRC; the instruction is in `stuffed`
  if (len > 0xFFFF)
    throw Error("dynamixel: packet of " + std::to_string(params.size()) + " parameter bytes is too long");
  Bytes out(kHeader, kHeader + 4);
  out.push_back(id);
  out.push_back(static_cast<std::uint8_t>(len & 0xFF));
  out.push_back(static_cast<std::uint8_t>(len >> 8));
  out.insert(out.end(), stuffed.begin(), stuffed.end());
  const std::uint16_t crc = crc16(out);
  out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
  return out;
}

Bytes le(std::uint32_t value, std::size_t size) {
  Bytes b(size);
  for (std::size_t i = 0; i < size; ++i) b[i] = static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF);
  return b;
}

std::uint32_t fromLe(const std::uint8_t* p, std::size_t size) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size && i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

Bytes pingPacket(std::uint8_t id) { return encode(id, static_cast<std::uint8_t>(Instruction::kPing), {}); }

Bytes readPacket(std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  Bytes p = le(address, 2);
  const Bytes l = le(length, 2);
  p.insert(p.end(), l.begin(), l.end());
  return encode(id, static_cast<std::uint8_t>(Instruction::kRead), p);
}

Bytes writePacket(std::uint8_t id, std::uint16_t address, const Bytes& data) {
  Bytes p = le(address, 2);
  p.insert(p.end(), data.begin(), data.end());
  return encode(id, static_cast<std::uint8_t>(Instruction::kWrite), p);
}

Bytes syncReadPacket(std::uint16_t address, std::uint16_t length, const std::vector<std::uint8_t>& ids) {
  Bytes p = le(address, 2);
  const Bytes l = le(length, 2);
  p.insert(p.end(), l.begin(), l.end());
  p.insert(p.end(), ids.begin(), ids.end());
  return encode(kBroadcastId, static_cast<std::uint8_t>(Instruction::kSyncRead), p);
}

Bytes syncWritePacket(std::uint16_t address, std::uint16_t length, const std::vector<SyncWriteItem>& items) {
  Bytes p = le(address, 2);
  const Bytes l = le(length, 2);
  p.insert(p.end(), l.begin(), l.end());
  for (const SyncWriteItem& it : items) {
    if (it.data.size() != length)
      throw Error("dynamixel: sync write to ID " + std::to_string(it.id) + ": " + std::to_string(it.data.size()) +
                  " data bytes, the packet's length is " + std::to_string(length));
    p.push_back(it.id);
    p.insert(p.end(), it.data.begin(), it.data.end());
  }
  return encode(kBroadcastId, static_cast<std::uint8_t>(Instruction::kSyncWrite), p);
}

Bytes statusPacket(std::uint8_t id, std::uint8_t error, const Bytes& data) {
  Bytes p{error};
  p.insert(p.end(), data.begin(), data.end());
  return encode(id, static_cast<std::uint8_t>(Instruction::kStatus), p);
}

// ---- PacketDecoder ----------------------------------------------------------

void PacketDecoder::feed(const std::uint8_t* data, std::size_t n) { buf_.insert(buf_.end(), data, data + n); }

void PacketDecoder::clear() { buf_.clear(); }

void PacketDecoder::drop(std::size_t n) {
  n = std::min(n, buf_.size());
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(n));
}

PacketDecoder::Event PacketDecoder::next(Packet& packet, std::string& reason) {
  // Where the header starts; a header cut at the end of the buffer is kept.
  std::size_t pos = 0;
  for (; pos < buf_.size(); ++pos) {
    std::size_t k = 0;
    while (k < 4 && pos + k < buf_.size() && buf_[pos + k] == kHeader[k]) ++k;
    if (k == 4 || pos + k == buf_.size()) break;
  }
  discarded_ += pos;
  drop(pos);
  if (buf_.size() < 7) return Event::kNeedMore;

  const std::size_t len = buf_[5] | (static_cast<std::size_t>(buf_[6]) << 8);
  const std::string id = std::to_string(buf_[4]);
  if (len < 3 || len > kMaxLength + 3) {
    reason = "packet from ID " + id + ": bad length " + std::to_string(len) + " (valid: 3.." +
             std::to_string(kMaxLength + 3) + ")";
    ++discarded_;
    drop(1);
    return Event::kRejected;
  }
  if (buf_.size() < 7 + len) return Event::kNeedMore;

  const std::uint16_t got = static_cast<std::uint16_t>(buf_[5 + len] | (buf_[6 + len] << 8));
  const std::uint16_t want = updateCrc(0, buf_.data(), 5 + len);
  if (got != want) {
    reason = "packet from ID " + id + ": CRC mismatch (received " + hex(got, 4) + ", computed " + hex(want, 4) + ")";
    ++discarded_;
    drop(1);
    return Event::kRejected;
  }
  const Bytes field = unstuff(Bytes(buf_.begin() + 7, buf_.begin() + 5 + static_cast<std::ptrdiff_t>(len)));
  packet.id = buf_[4];
  packet.instruction = field[0];
  packet.params.assign(field.begin() + 1, field.end());
  drop(7 + len);
  if (packet.isStatus() && packet.params.empty()) {
    reason = "status packet from ID " + id + " without its error byte";
    return Event::kRejected;
  }
  return Event::kPacket;
}

}  // namespace vsgrasp::dynamixel

#include "vsgrasp/dynamixel/control_table.h"

namespace vsgrasp::dynamixel::xseries {

std::string hardwareErrorNames(std::uint8_t bits) {
  if (bits == 0) return "none";
  std::string s;
  for (int b = 0; b < 8; ++b) {
    if (!(bits & (1u << b))) continue;
    std::string name;
    switch (b) {
      case 0:
        name = "input voltage";
        break;
      case 2:
        name = "overheating";
        break;
      case 3:
        name = "motor encoder";
        break;
      case 4:
        name = "electrical shock";
        break;
      case 5:
        name = "overload";
        break;
      default:
        name = "bit " + std::to_string(b);
    }
    s += (s.empty() ? "" : ", ") + name;
  }
  return s;
}

}  // namespace vsgrasp::dynamixel::xseries
