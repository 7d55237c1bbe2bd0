#include "vsgrasp/dynamixel/serial_bus.h"

#include <termios.h>

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <cmath>

namespace vsgrasp::dynamixel {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

double steadyNow_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

struct SerialBus::Impl {
  std::string port_name;
  double timeout_s = 0.02;
  asio::io_context io;
  asio::serial_port port{io};
  PacketDecoder decoder;
  std::array<std::uint8_t, 512> rx{};
  double last_rx_s = 0;
};

SerialBus::SerialBus(const std::string& port, unsigned baud_bps, double timeout_s) : impl_(std::make_unique<Impl>()) {
  impl_->port_name = port;
  setTimeout(timeout_s);
  try {
    impl_->port.open(port);
  } catch (const boost::system::system_error& e) {
    throw BusError(BusError::Kind::kPort, -1, where(), "cannot open the serial port: " + e.code().message());
  }
  try {
    using B = asio::serial_port_base;
    impl_->port.set_option(B::baud_rate(baud_bps));
    impl_->port.set_option(B::character_size(8));
    impl_->port.set_option(B::parity(B::parity::none));
    impl_->port.set_option(B::stop_bits(B::stop_bits::one));
    impl_->port.set_option(B::flow_control(B::flow_control::none));
  } catch (const boost::system::system_error& e) {
    throw BusError(BusError::Kind::kPort, -1, where(),
                   "cannot set " + std::to_string(baud_bps) + " bit/s, 8N1: " + e.code().message());
  }
}

SerialBus::~SerialBus() = default;

const std::string& SerialBus::port() const { return impl_->port_name; }
double SerialBus::timeout_s() const { return impl_->timeout_s; }
void SerialBus::setTimeout(double timeout_s) {
  if (!(timeout_s > 0) || !std::isfinite(timeout_s)) throw Error(where() + "timeout must be > 0 s");
  impl_->timeout_s = timeout_s;
}

std::string SerialBus::where(int id) const {
  std::string s = "dynamixel bus " + impl_->port_name + ": ";
  if (id >= 0) s += "servo ID " + std::to_string(id) + ": ";
  return s;
}

void SerialBus::send(const Bytes& packet) {
  impl_->decoder.clear();
  ::tcflush(impl_->port.native_handle(), TCIFLUSH);
  boost::system::error_code ec;
  asio::write(impl_->port, asio::buffer(packet), ec);
  if (ec) throw BusError(BusError::Kind::kPort, -1, where(), "write failed: " + ec.message());
}

Status SerialBus::receive(std::uint8_t id) {
  Impl& m = *impl_;
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m.timeout_s));
  for (;;) {
    Packet p;
    std::string reason;
    const PacketDecoder::Event ev = m.decoder.next(p, reason);
    if (ev == PacketDecoder::Event::kPacket) {
      if (p.isStatus() && p.id == id) return Status{std::move(p), m.last_rx_s};
      continue;  // another servo's reply or an instruction echo
    }
    if (ev == PacketDecoder::Event::kRejected) {
      ++rejected_;
      throw BusError(BusError::Kind::kCorrupt, id, where(id), "status packet rejected: " + reason);
    }
    const auto now = Clock::now();
    if (now >= deadline) {
      const long ms = std::lround(m.timeout_s * 1e3);
      throw BusError(BusError::Kind::kTimeout, id, where(id), "no status packet within " + std::to_string(ms) + " ms");
    }
    // Async read raced against the deadline: run_for returns at the deadline
    // at the latest, and a cancelled read completes before we go on.
    bool done = false;
    boost::system::error_code error;
    m.port.async_read_some(asio::buffer(m.rx), [&](const boost::system::error_code& ec, std::size_t n) {
      done = true;
      error = ec;
      if (!ec && n > 0) {
        m.decoder.feed(m.rx.data(), n);
        m.last_rx_s = steadyNow_s();
      }
    });
    m.io.restart();
    m.io.run_for(deadline - now);
    if (!done) {
      boost::system::error_code ignored;
      m.port.cancel(ignored);
      m.io.restart();
      m.io.run();
    }
    if (error && error != asio::error::operation_aborted)
      throw BusError(BusError::Kind::kPort, id, where(id), "read failed: " + error.message());
  }
}

void SerialBus::checkResult(const Status& s) const {
  const std::uint8_t r = s.packet.resultError();
  if (r != 0)
    throw BusError(BusError::Kind::kResult, s.packet.id, where(s.packet.id),
                   "result error " + std::to_string(r) + " (" + resultErrorName(r) + ")");
}

Status SerialBus::ping(std::uint8_t id) {
  send(pingPacket(id));
  Status s = receive(id);
  checkResult(s);
  return s;
}

Status SerialBus::read(std::uint8_t id, xseries::Item item) {
  send(readPacket(id, item.address, item.size));
  Status s = receive(id);
  checkResult(s);
  if (s.packet.data().size() != item.size)
    throw BusError(BusError::Kind::kCorrupt, id, where(id),
                   "read of address " + std::to_string(item.address) + " returned " +
                       std::to_string(s.packet.data().size()) + " bytes, expected " + std::to_string(item.size));
  return s;
}

Status SerialBus::write(std::uint8_t id, xseries::Item item, std::uint32_t value) {
  send(writePacket(id, item.address, le(value, item.size)));
  Status s = receive(id);
  checkResult(s);
  return s;
}

std::vector<Status> SerialBus::syncRead(xseries::Item item, const std::vector<std::uint8_t>& ids) {
  send(syncReadPacket(item.address, item.size, ids));
  std::vector<Status> out;
  out.reserve(ids.size());
  for (const std::uint8_t id : ids) {
    Status s = receive(id);
    checkResult(s);
    if (s.packet.data().size() != item.size)
      throw BusError(BusError::Kind::kCorrupt, id, where(id),
                     "sync read returned " + std::to_string(s.packet.data().size()) + " bytes, expected " +
                         std::to_string(item.size));
    out.push_back(std::move(s));
  }
  return out;
}

void SerialBus::syncWrite(xseries::Item item, const std::vector<std::pair<std::uint8_t, std::uint32_t>>& values) {
  std::vector<SyncWriteItem> items;
  items.reserve(values.size());
  for (const auto& [id, v] : values) items.push_back({id, le(v, item.size)});
  send(syncWritePacket(item.address, item.size, items));
}

}  // namespace vsgrasp::dynamixel
