#pragma once
// The part of the Dynamixel X-series control table (XM430, XL430, XC430, ...)
// this driver and the simulated bus use: addresses and sizes in bytes, and the
// units of the values. EEPROM items (address < 64) can be written only with
// the torque off.
#include <cstdint>
#include <string>

namespace vsgrasp::dynamixel::xseries {

struct Item {
  std::uint16_t address;
  std::uint16_t size;  // bytes, little-endian
};

constexpr Item kModelNumber{0, 2};
constexpr Item kFirmwareVersion{6, 1};
constexpr Item kId{7, 1};
constexpr Item kBaudRate{8, 1};
constexpr Item kOperatingMode{11, 1};        // 3 = position control (the default)
constexpr Item kTorqueEnable{64, 1};         // 0 off, 1 on; the first RAM item
constexpr Item kHardwareErrorStatus{70, 1};  // bits below
constexpr Item kProfileVelocity{112, 4};     // 0.229 rpm per unit; 0 = as fast as it can
constexpr Item kGoalPosition{116, 4};        // ticks
constexpr Item kMoving{122, 1};              // 1 while the profile has not reached the goal
constexpr Item kPresentPosition{132, 4};     // ticks, signed 32 bit
constexpr std::uint16_t kTableSize = 147;    // through Present Temperature (146)

constexpr std::uint16_t kFirstRamAddress = kTorqueEnable.address;
constexpr std::uint8_t kPositionControlMode = 3;
constexpr int kTicksPerRevolution = 4096;  // position mode range 0..4095
constexpr double kProfileVelocityUnitRpm = 0.229;

// Hardware Error Status bits (address 70).
constexpr std::uint8_t kInputVoltageError = 1u << 0;
constexpr std::uint8_t kOverheatingError = 1u << 2;
constexpr std::uint8_t kMotorEncoderError = 1u << 3;
constexpr std::uint8_t kElectricalShockError = 1u << 4;
constexpr std::uint8_t kOverloadError = 1u << 5;

// "overload", "overheating, overload", ...; "none" for 0; unknown bits as "bit N".
std::string hardwareErrorNames(std::uint8_t bits);

}  // namespace vsgrasp::dynamixel::xseries
