// The Dynamixel Protocol 2.0 layer against the e-manual's example packets, and
// DynamixelPanTilt against the simulated servo bus on a pseudo-terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <thread>

#include "../../test_util.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/dynamixel/control_table.h"
#include "vsgrasp/dynamixel/dynamixel_pan_tilt.h"
#include "vsgrasp/dynamixel/protocol.h"
#include "vsgrasp/dynamixel/serial_bus.h"
#include "vsgrasp/dynamixel/servo_bus_simulator.h"

using namespace vsgrasp;
using namespace vsgrasp::dynamixel;

namespace {

const std::string kConfigFile = std::string(VSGRASP_CONFIG_DIR) + "/pan_tilt_dynamixel.yaml";

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The YAML text with the value of `field` ("port", "pan.zero_tick") replaced; comments dropped on that line.
std::string withField(const std::string& text, const std::string& field, const std::string& value) {
  const auto dot = field.find('.');
  const std::string section = dot == std::string::npos ? "" : field.substr(0, dot);
  const std::string key = dot == std::string::npos ? field : field.substr(dot + 1);
  std::istringstream in(text);
  std::ostringstream out;
  std::string line, current;
  bool replaced = false;
  while (std::getline(in, line)) {
    const bool top = !line.empty() && line[0] != ' ' && line[0] != '#';
    if (top) current = line.substr(0, line.find(':'));
    const std::string indent = section.empty() ? "" : "  ";
    const std::string start = indent + key + ":";
    const bool in_section = section.empty() ? top : (!top && current == section);
    if (!replaced && in_section && line.rfind(start, 0) == 0) {
      line = start + " " + value;
      replaced = true;
    }
    out << line << "\n";
  }
  EXPECT_TRUE(replaced) << "no field " << field << " in the config text";
  return out.str();
}

DynamixelPanTiltConfig parseConfig(const std::string& text) {
  return readDynamixelPanTiltConfig(ConfigNode::parse(text, "pan_tilt_dynamixel.yaml"));
}

Bytes hexBytes(std::initializer_list<int> v) { return Bytes(v.begin(), v.end()); }

}  // namespace

// ---- Protocol ---------------------------------------------------------------

// The e-manual's example packets (Protocol 2.0, section "Instruction Details"), byte for byte.
TEST(DynamixelProtocol, EncodesTheEmanualExamplePackets) {
  EXPECT_EQ(pingPacket(1), hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
  // Write 512 to Goal Position (116) of ID 1.
  EXPECT_EQ(writePacket(1, 116, le(512, 4)),
            hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x74, 0x00, 0x00, 0x02, 0x00, 0x00, 0xCA, 0x89}));
  // Read 4 bytes of Present Position (132) of ID 1.
  EXPECT_EQ(readPacket(1, 132, 4),
            hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15}));
  // Sync Read of Present Position of IDs 1 and 2.
  EXPECT_EQ(syncReadPacket(132, 4, {1, 2}),
            hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE, 0xFA}));
  // Sync Write of Goal Position: ID 1 -> 150, ID 2 -> 170.
  EXPECT_EQ(syncWritePacket(116, 4, {{1, le(150, 4)}, {2, le(170, 4)}}),
            hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00,
                      0x01, 0x96, 0x00, 0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87}));
  // Ping's status from an XM430-W210 (model 1030, firmware 38).
  EXPECT_EQ(statusPacket(1, 0, {0x06, 0x04, 0x26}),
            hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D}));
  // The CRC alone, over everything before it.
  const Bytes ping = pingPacket(1);
  EXPECT_EQ(updateCrc(0, ping.data(), ping.size() - 2), 0x4E19);
  EXPECT_THROW(syncWritePacket(116, 4, {{1, le(150, 2)}}), Error);
}

TEST(DynamixelProtocol, StuffsAndUnstuffsTheHeaderPattern) {
  EXPECT_EQ(stuff(hexBytes({0xFF, 0xFF, 0xFD})), hexBytes({0xFF, 0xFF, 0xFD, 0xFD}));
  EXPECT_EQ(stuff(hexBytes({0x01, 0xFF, 0xFF, 0xFD, 0xFD, 0xFF})),
            hexBytes({0x01, 0xFF, 0xFF, 0xFD, 0xFD, 0xFD, 0xFF}));
  EXPECT_EQ(stuff(hexBytes({0xFF, 0xFD, 0xFF, 0xFD})), hexBytes({0xFF, 0xFD, 0xFF, 0xFD}));  // no FF FF FD: unchanged
  EXPECT_EQ(unstuff(hexBytes({0xFF, 0xFF, 0xFD, 0xFD})), hexBytes({0xFF, 0xFF, 0xFD}));
  // Random fields rich in FF and FD survive the round trip.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, 3);
  for (int trial = 0; trial < 500; ++trial) {
    Bytes b(1 + trial % 40);
    for (auto& x : b) x = std::array<std::uint8_t, 4>{0xFF, 0xFD, 0x00, 0x55}[pick(rng)];
    ASSERT_EQ(unstuff(stuff(b)), b) << "trial " << trial;
  }
}

// A Write whose data holds FF FF FD: LEN counts the stuffed byte, the decoder gives the data back.
TEST(DynamixelProtocol, PacketWithTheHeaderPatternInItsDataRoundTrips) {
  const Bytes data = hexBytes({0xFF, 0xFF, 0xFD, 0x00});
  const Bytes wire = writePacket(3, 116, data);
  // INST + 2 address bytes + 4 data + 1 stuffed + 2 CRC.
  EXPECT_EQ(wire[5] | (wire[6] << 8), 1 + 2 + 4 + 1 + 2);
  EXPECT_EQ(wire.size(), 7u + 10u);
  PacketDecoder d;
  d.feed(wire);
  Packet p;
  std::string reason;
  ASSERT_EQ(d.next(p, reason), PacketDecoder::Event::kPacket) << reason;
  EXPECT_EQ(p.id, 3);
  EXPECT_EQ(p.instruction, static_cast<std::uint8_t>(Instruction::kWrite));
  EXPECT_EQ(p.params, hexBytes({0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00}));
}

TEST(DynamixelProtocol, DecoderFindsPacketsBetweenGarbageAndAcrossReads) {
  const Bytes a = statusPacket(1, 0, le(2048, 4));
  const Bytes b = statusPacket(2, kAlertBit, le(100, 4));
  Bytes stream = hexBytes({0x00, 0xFF, 0x13, 0xFF, 0xFF, 0xFD});  // garbage, even a partial header
  stream.insert(stream.end(), a.begin(), a.end());
  stream.insert(stream.end(), {0x42, 0xFF});
  stream.insert(stream.end(), b.begin(), b.end());
  PacketDecoder d;
  std::vector<Packet> got;
  for (const std::uint8_t byte : stream) {  // one byte per read: the worst split
    d.feed(&byte, 1);
    Packet p;
    std::string reason;
    for (auto ev = d.next(p, reason); ev != PacketDecoder::Event::kNeedMore; ev = d.next(p, reason)) {
      ASSERT_EQ(ev, PacketDecoder::Event::kPacket) << reason;
      got.push_back(p);
    }
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, 1);
  EXPECT_TRUE(got[0].isStatus());
  EXPECT_FALSE(got[0].alert());
  EXPECT_EQ(fromLe(got[0].data()), 2048u);
  EXPECT_EQ(got[1].id, 2);
  EXPECT_TRUE(got[1].alert());
  EXPECT_EQ(got[1].resultError(), 0);
  EXPECT_EQ(d.discardedBytes(), 6u + 2u);
}

TEST(DynamixelProtocol, DecoderRejectsBadCrcAndBadLengthAndResynchronises) {
  const Bytes good = statusPacket(2, 0, le(1234, 4));
  Packet p;
  std::string reason;
  {  // one flipped bit: rejected with the reason, the next packet still found
    Bytes bad = statusPacket(1, 0, le(99, 4));
    bad[9] ^= 0x04;
    PacketDecoder d;
    d.feed(bad);
    d.feed(good);
    ASSERT_EQ(d.next(p, reason), PacketDecoder::Event::kRejected);
    EXPECT_NE(reason.find("CRC mismatch"), std::string::npos) << reason;
    EXPECT_NE(reason.find("ID 1"), std::string::npos) << reason;
    ASSERT_EQ(d.next(p, reason), PacketDecoder::Event::kPacket) << reason;
    EXPECT_EQ(p.id, 2);
  }
  {  // LEN below the minimum
    PacketDecoder d;
    d.feed(hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x02, 0x00, 0x55, 0x00}));
    ASSERT_EQ(d.next(p, reason), PacketDecoder::Event::kRejected);
    EXPECT_NE(reason.find("bad length 2"), std::string::npos) << reason;
  }
  {  // LEN far too long (a corrupted length byte)
    PacketDecoder d;
    d.feed(hexBytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x00, 0xF0, 0x55}));
    ASSERT_EQ(d.next(p, reason), PacketDecoder::Event::kRejected);
    EXPECT_NE(reason.find("bad length 61440"), std::string::npos) << reason;
  }
  {  // a truncated packet then a whole one: the cut one's LEN swallows part of the next, then fails its CRC
    Bytes cut = statusPacket(1, 0, le(5, 4));
    cut.resize(cut.size() - 4);
    PacketDecoder d;
    d.feed(cut);
    EXPECT_EQ(d.next(p, reason), PacketDecoder::Event::kNeedMore);  // still waiting: may be complete later
    d.feed(good);
    std::vector<PacketDecoder::Event> events;
    for (auto ev = d.next(p, reason); ev != PacketDecoder::Event::kNeedMore; ev = d.next(p, reason)) {
      events.push_back(ev);
      if (ev == PacketDecoder::Event::kPacket) break;
    }
    ASSERT_FALSE(events.empty());
    EXPECT_EQ(events.front(), PacketDecoder::Event::kRejected);
    ASSERT_EQ(events.back(), PacketDecoder::Event::kPacket);
    EXPECT_EQ(p.id, 2);
    EXPECT_EQ(fromLe(p.data()), 1234u);
  }
}

TEST(DynamixelProtocol, NamesResultAndHardwareErrors) {
  EXPECT_EQ(resultErrorName(7), "access error");
  EXPECT_EQ(resultErrorName(3), "CRC error");
  EXPECT_EQ(xseries::hardwareErrorNames(xseries::kOverloadError), "overload");
  EXPECT_EQ(xseries::hardwareErrorNames(xseries::kOverheatingError | xseries::kInputVoltageError),
            "input voltage, overheating");
  EXPECT_EQ(xseries::hardwareErrorNames(xseries::kMotorEncoderError | xseries::kElectricalShockError),
            "motor encoder, electrical shock");
}

TEST(DynamixelProtocol, MapsTicksAndProfileVelocity) {
  DynamixelAxisConfig a;
  a.zero_tick = 1000;
  a.direction = -1;
  EXPECT_EQ(radToTick(a, 0), 1000);
  EXPECT_EQ(radToTick(a, M_PI / 2), 1000 - 1024);
  EXPECT_NEAR(tickToRad(a, 1000 - 1024), M_PI / 2, 1e-12);
  // 2 rad/s = 19.099 rpm = 83.4 units of 0.229 rpm.
  EXPECT_EQ(profileVelocityUnits(2.0), 83u);
  EXPECT_EQ(profileVelocityUnits(1e-4), 1u);  // never 0, which would mean "unlimited"
}

// ---- The serial bus and the driver on the simulated bus -----------------------------

class DynamixelSim : public ::testing::Test {
 protected:
  DynamixelSim() : sim_({{1, 1020, 2048}, {2, 1020, 2048}}) {
    config_.port = sim_.port();
    config_.timeout_s = 0.02;
    config_.retries = 1;
    config_.profile_velocity_rad_s = 6.0;
  }
  ServoBusSimulator sim_;
  DynamixelPanTiltConfig config_;
};

TEST_F(DynamixelSim, BusPingsReadsAndNamesAMissingServo) {
  SerialBus bus(sim_.port(), 1000000, 0.02);
  const Status s = bus.ping(1);
  EXPECT_EQ(fromLe(s.packet.data().data(), 2), 1020u);
  EXPECT_GT(s.stamp_s, 0);
  EXPECT_EQ(fromLe(bus.read(2, xseries::kPresentPosition).packet.data()), 2048u);
  EXPECT_ERROR_MENTIONS(bus.ping(9), sim_.port(), "servo ID 9", "no status packet within 20 ms");
  // Present Position is read-only: the servo's access error is named.
  EXPECT_ERROR_MENTIONS(bus.write(1, xseries::kPresentPosition, 5), "servo ID 1", "result error 7", "access error");
}

TEST_F(DynamixelSim, ConfigureActivateAndDeactivate) {
  DynamixelPanTilt pt(config_);
  EXPECT_EQ(pt.lifecycle(), DynamixelPanTilt::Lifecycle::kUnconfigured);
  EXPECT_NE(pt.state().fault.find("not configured"), std::string::npos);
  EXPECT_ERROR_MENTIONS(pt.command(0, 0), "not active");
  pt.configure();
  EXPECT_EQ(pt.lifecycle(), DynamixelPanTilt::Lifecycle::kInactive);
  EXPECT_FALSE(sim_.torqueEnabled(1));
  pt.activate();
  EXPECT_EQ(pt.lifecycle(), DynamixelPanTilt::Lifecycle::kActive);
  EXPECT_TRUE(sim_.torqueEnabled(1));
  EXPECT_TRUE(sim_.torqueEnabled(2));
  EXPECT_EQ(sim_.profileVelocity(1), profileVelocityUnits(6.0));
  EXPECT_EQ(sim_.profileVelocity(2), profileVelocityUnits(6.0));
  const PanTiltState s = pt.state();
  EXPECT_EQ(s.fault, "");
  EXPECT_NEAR(s.measured.x(), 0, 1e-9);  // the sim starts at 2048 = zero_tick
  EXPECT_EQ(pt.name(), "pan-tilt " + sim_.port());
  pt.deactivate();
  EXPECT_FALSE(sim_.torqueEnabled(1));
  EXPECT_FALSE(sim_.torqueEnabled(2));
}

TEST_F(DynamixelSim, StateConvergesToTheCommandWithIncreasingStamps) {
  DynamixelPanTilt pt(config_);
  pt.configure();
  pt.activate();
  pt.command(0.5, -0.3);
  // At 6 rad/s the pan needs ~83 ms: the first reading is on the way, not there.
  PanTiltState s = pt.state();
  EXPECT_LT(s.measured.x(), 0.45);
  // The Sync Write has no reply; the Sync Read after it is answered after it was applied.
  EXPECT_EQ(sim_.goalPosition(1), radToTick(config_.pan, 0.5));
  EXPECT_EQ(sim_.goalPosition(2), radToTick(config_.tilt, -0.3));
  double last_stamp = s.stamp_s, midway = -1;
  const double tol = 2 * 2 * M_PI / 4096;  // two ticks
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (std::chrono::steady_clock::now() < until) {
    s = pt.state();
    ASSERT_EQ(s.fault, "");
    EXPECT_GT(s.stamp_s, last_stamp);
    last_stamp = s.stamp_s;
    if (midway < 0 && s.measured.x() > 0.1 && s.measured.x() < 0.4) midway = s.measured.x();
    if ((s.measured - Eigen::Vector2d(0.5, -0.3)).cwiseAbs().maxCoeff() < tol) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_NEAR(s.measured.x(), 0.5, tol);
  EXPECT_NEAR(s.measured.y(), -0.3, tol);
  EXPECT_GT(midway, 0) << "never saw the pan on its way";
  EXPECT_NEAR(s.commanded.x(), 0.5, 1e-12);
  EXPECT_LT(std::abs(s.stamp_s - steadyNow_s()), 1.0);  // the steady clock
}

TEST_F(DynamixelSim, CommandsAreClippedToTheLimitsAndMappedPerAxis) {
  config_.pan.zero_tick = 1500;
  config_.pan.direction = -1;
  DynamixelPanTilt pt(config_);
  pt.configure();
  pt.activate();
  pt.command(5.0, -5.0);
  const PanTiltState s = pt.state();
  EXPECT_DOUBLE_EQ(s.commanded.x(), config_.pan.max_rad);
  EXPECT_DOUBLE_EQ(s.commanded.y(), config_.tilt.min_rad);
  EXPECT_EQ(sim_.goalPosition(1), 1500 - static_cast<int>(std::lround(1.57 * 4096 / (2 * M_PI))));
  EXPECT_EQ(sim_.goalPosition(2), 2048 + static_cast<int>(std::lround(-0.50 * 4096 / (2 * M_PI))));
  // Activation held the present position: the pan started at tick 2048 = (1500-2048)/-651.9 rad.
  EXPECT_ERROR_MENTIONS(pt.command(NAN, 0), "not finite");
}

TEST_F(DynamixelSim, ACorruptedReplyIsRetriedOrNamedAsAFault) {
  DynamixelPanTilt pt(config_);  // retries 1
  pt.configure();
  pt.activate();
  const auto before = pt.statistics();
  sim_.corruptNextReply();
  EXPECT_EQ(pt.state().fault, "");
  EXPECT_EQ(pt.statistics().retries, before.retries + 1);

  config_.retries = 0;
  DynamixelPanTilt strict(config_);
  strict.configure();
  strict.activate();
  sim_.corruptNextReply();
  const std::string fault = strict.state().fault;
  EXPECT_NE(fault.find("pan-tilt " + sim_.port()), std::string::npos) << fault;
  EXPECT_NE(fault.find("pan servo (ID 1)"), std::string::npos) << fault;
  EXPECT_NE(fault.find("CRC mismatch"), std::string::npos) << fault;
}

TEST_F(DynamixelSim, DroppedRepliesTimeOutLatchAFaultAndReactivationRecovers) {
  DynamixelPanTilt pt(config_);
  pt.configure();
  pt.activate();
  sim_.dropNextReplies(1);  // one lost reply: the retry recovers
  EXPECT_EQ(pt.state().fault, "");
  // Both attempts lose both replies (2 servos x 2 attempts): a fault naming the first servo.
  sim_.dropNextReplies(4);
  const auto t0 = std::chrono::steady_clock::now();
  PanTiltState s = pt.state();
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(s.fault.find("pan servo (ID 1)"), std::string::npos) << s.fault;
  EXPECT_NE(s.fault.find("no status packet within 20 ms"), std::string::npos) << s.fault;
  EXPECT_LT(took_s, 0.5);  // two timeouts, no hang
  // Latched: the bus works again, but the fault stays and commands are refused.
  EXPECT_EQ(pt.state().fault, s.fault);
  EXPECT_ERROR_MENTIONS(pt.command(0.1, 0.1), "pan servo (ID 1)", "no status packet");
  pt.activate();
  EXPECT_EQ(pt.state().fault, "");
  EXPECT_NO_THROW(pt.command(0.1, 0.1));
  EXPECT_EQ(pt.statistics().failures, 1u);
}

TEST_F(DynamixelSim, AnOverloadAlertIsAFaultNamingTheServo) {
  DynamixelPanTilt pt(config_);
  pt.configure();
  pt.activate();
  sim_.setHardwareError(2, xseries::kOverloadError);
  const std::string fault = pt.state().fault;
  EXPECT_EQ(fault, "pan-tilt " + sim_.port() + ": tilt servo (ID 2): hardware error: overload");
  EXPECT_FALSE(sim_.torqueEnabled(2));  // the servo's own shutdown
  EXPECT_ERROR_MENTIONS(pt.command(0, 0), "overload");
  // Still in alarm: activation refuses; once cleared (a reboot on a real servo), it succeeds.
  EXPECT_ERROR_MENTIONS(pt.activate(), "tilt servo (ID 2)", "overload");
  sim_.setHardwareError(2, 0);
  pt.activate();
  EXPECT_EQ(pt.state().fault, "");
  EXPECT_TRUE(sim_.torqueEnabled(2));
}

TEST_F(DynamixelSim, ConfigureNamesAMissingServoAndAMissingPort) {
  config_.tilt.id = 7;
  DynamixelPanTilt missing(config_);
  EXPECT_ERROR_MENTIONS(missing.configure(), "pan-tilt " + sim_.port(), "tilt servo (ID 7)", "no status packet");
  EXPECT_EQ(missing.lifecycle(), DynamixelPanTilt::Lifecycle::kUnconfigured);

  config_.port = "/dev/vsgrasp-no-such-port";
  DynamixelPanTilt none(config_);
  EXPECT_ERROR_MENTIONS(none.configure(), "/dev/vsgrasp-no-such-port", "cannot open the serial port");
}

TEST(DynamixelSimShutdown, TheSimulatorStopsPromptlyUnderADriver) {
  DynamixelPanTiltConfig c;
  c.timeout_s = 0.02;
  c.retries = 0;
  auto sim = std::make_unique<ServoBusSimulator>(std::vector<SimulatedServo>{{1}, {2}});
  c.port = sim->port();
  DynamixelPanTilt pt(c);
  pt.configure();
  pt.activate();
  pt.command(0.2, 0.2);
  const auto t0 = std::chrono::steady_clock::now();
  sim.reset();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  EXPECT_FALSE(pt.state().fault.empty());  // the bus is gone: a fault, not a hang
}

// ---- Configuration ------------------------------------------------------------

TEST(DynamixelConfig, ReadsTheShippedFileAsWritten) {
  const DynamixelPanTiltConfig c = loadDynamixelPanTiltConfig(kConfigFile);
  EXPECT_EQ(c.port, "/dev/ttyUSB0");
  EXPECT_EQ(c.baud_bps, 1000000u);
  EXPECT_DOUBLE_EQ(c.timeout_s, 0.02);
  EXPECT_EQ(c.retries, 1);
  EXPECT_DOUBLE_EQ(c.profile_velocity_rad_s, 2.0);
  EXPECT_EQ(c.pan.id, 1);
  EXPECT_EQ(c.tilt.id, 2);
  EXPECT_EQ(c.pan.zero_tick, 2048);
  EXPECT_EQ(c.tilt.direction, 1);
  EXPECT_DOUBLE_EQ(c.pan.min_rad, -1.57);
  EXPECT_DOUBLE_EQ(c.tilt.max_rad, 1.30);
}

// Every field changed in the text changes the loaded value: none is ignored.
TEST(DynamixelConfig, ReadsEveryField) {
  const std::string text = readText(kConfigFile);
  using C = DynamixelPanTiltConfig;
  const std::vector<std::tuple<std::string, std::string, std::function<bool(const C&)>>> cases = {
      {"port", "/dev/ttyACM3", [](const C& c) { return c.port == "/dev/ttyACM3"; }},
      {"baud_bps", "57600", [](const C& c) { return c.baud_bps == 57600; }},
      {"timeout_s", "0.1", [](const C& c) { return c.timeout_s == 0.1; }},
      {"retries", "3", [](const C& c) { return c.retries == 3; }},
      {"profile_velocity_rad_s", "4.5", [](const C& c) { return c.profile_velocity_rad_s == 4.5; }},
      {"pan.id", "5", [](const C& c) { return c.pan.id == 5; }},
      {"pan.zero_tick", "2000", [](const C& c) { return c.pan.zero_tick == 2000; }},
      {"pan.direction", "-1", [](const C& c) { return c.pan.direction == -1; }},
      {"pan.min_rad", "-1.0", [](const C& c) { return c.pan.min_rad == -1.0; }},
      {"pan.max_rad", "1.0", [](const C& c) { return c.pan.max_rad == 1.0; }},
      {"tilt.id", "6", [](const C& c) { return c.tilt.id == 6; }},
      {"tilt.zero_tick", "2100", [](const C& c) { return c.tilt.zero_tick == 2100; }},
      {"tilt.direction", "-1", [](const C& c) { return c.tilt.direction == -1; }},
      {"tilt.min_rad", "-0.2", [](const C& c) { return c.tilt.min_rad == -0.2; }},
      {"tilt.max_rad", "0.9", [](const C& c) { return c.tilt.max_rad == 0.9; }},
  };
  for (const auto& [field, value, check] : cases) {
    const C c = parseConfig(withField(text, field, value));
    EXPECT_TRUE(check(c)) << field << ": " << value << " not read";
  }
}

TEST(DynamixelConfig, NamesTheFileAndFieldOfABadValue) {
  const std::string text = readText(kConfigFile);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"port", "\"\""},         {"baud_bps", "1200000"},         {"baud_bps", "115"},     {"timeout_s", "0"},
      {"retries", "9"},         {"profile_velocity_rad_s", "0"}, {"pan.id", "253"},       {"pan.zero_tick", "4096"},
      {"pan.direction", "0"},   {"pan.min_rad", "-4"},           {"pan.max_rad", "-1.6"}, {"tilt.id", "1"},
      {"tilt.zero_tick", "-1"}, {"tilt.direction", "2"},         {"tilt.max_rad", "3.2"}, {"tilt.min_rad", "-3.2"},
  };
  for (const auto& [field, value] : bad) {
    SCOPED_TRACE(field + ": " + value);
    EXPECT_ERROR_MENTIONS(parseConfig(withField(text, field, value)), "pan_tilt_dynamixel.yaml", field);
  }
  // In range alone, but -1.57 rad from tick 100 is below tick 0: the limit is named with the mapping.
  EXPECT_ERROR_MENTIONS(parseConfig(withField(text, "pan.zero_tick", "100")), "pan_tilt_dynamixel.yaml", "pan.min_rad",
                        "outside 0..4095");
  EXPECT_ERROR_MENTIONS(parseConfig(text + "baud: 57600\n"), "pan_tilt_dynamixel.yaml", "baud");
  EXPECT_ERROR_MENTIONS(parseConfig(withField(text, "pan.direction", "1\n  offset_rad: 0")), "pan.offset_rad");
}
