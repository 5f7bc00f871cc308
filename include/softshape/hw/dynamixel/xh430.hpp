#pragma once
// Dynamixel XH430-W350 control table, values and unit conversions.

#include <array>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <string>

namespace softshape::hw::xh430 {

/// Model Number(0) of the XH430-W350.
inline constexpr std::uint16_t kModelNumber = 1000;
/// EEPROM is addresses [0, kEepromEnd): writable only while Torque Enable(64) = 0.
inline constexpr std::uint16_t kEepromEnd = 64;
/// Bytes of control-table memory modelled (up to Present Temperature(146) and a little beyond).
inline constexpr std::size_t kControlTableSize = 256;

enum class Access : std::uint8_t { kRead, kReadWrite };

/// One control-table item. `min`/`max` bound writes (Data Range Error outside).
struct Item {
  std::uint16_t address;
  std::uint8_t size;  ///< bytes: 1, 2 or 4
  Access access;
  bool is_signed;
  std::int32_t default_value;
  std::int32_t min;
  std::int32_t max;
  const char* name;
};

// Addresses of the items the project uses.
inline constexpr std::uint16_t kAddrModelNumber = 0;
inline constexpr std::uint16_t kAddrFirmwareVersion = 6;
inline constexpr std::uint16_t kAddrId = 7;
inline constexpr std::uint16_t kAddrBaudRate = 8;
inline constexpr std::uint16_t kAddrReturnDelayTime = 9;
inline constexpr std::uint16_t kAddrDriveMode = 10;
inline constexpr std::uint16_t kAddrOperatingMode = 11;
inline constexpr std::uint16_t kAddrHomingOffset = 20;
inline constexpr std::uint16_t kAddrMovingThreshold = 24;
inline constexpr std::uint16_t kAddrCurrentLimit = 38;
inline constexpr std::uint16_t kAddrVelocityLimit = 44;
inline constexpr std::uint16_t kAddrShutdown = 63;
inline constexpr std::uint16_t kAddrTorqueEnable = 64;
inline constexpr std::uint16_t kAddrLed = 65;
inline constexpr std::uint16_t kAddrStatusReturnLevel = 68;
inline constexpr std::uint16_t kAddrRegisteredInstruction = 69;
inline constexpr std::uint16_t kAddrHardwareErrorStatus = 70;
inline constexpr std::uint16_t kAddrGoalPwm = 100;
inline constexpr std::uint16_t kAddrGoalCurrent = 102;
inline constexpr std::uint16_t kAddrGoalVelocity = 104;
inline constexpr std::uint16_t kAddrGoalPosition = 116;
inline constexpr std::uint16_t kAddrRealtimeTick = 120;
inline constexpr std::uint16_t kAddrMoving = 122;
inline constexpr std::uint16_t kAddrPresentCurrent = 126;
inline constexpr std::uint16_t kAddrPresentVelocity = 128;
inline constexpr std::uint16_t kAddrPresentPosition = 132;
inline constexpr std::uint16_t kAddrPresentInputVoltage = 144;
inline constexpr std::uint16_t kAddrPresentTemperature = 146;
/// One read of 10 bytes from 126 returns Present Current(2), Velocity(4), Position(4).
inline constexpr std::uint16_t kStateBlockAddress = kAddrPresentCurrent;
inline constexpr std::uint16_t kStateBlockLength = 10;

/// Every modelled item, sorted by address.
extern const std::array<Item, 58> kItems;

/// The item starting exactly at `address`, or nullptr.
[[nodiscard]] const Item* findItem(std::uint16_t address) noexcept;
/// The item containing byte `address`, or nullptr (undefined address).
[[nodiscard]] const Item* itemContaining(std::uint16_t address) noexcept;

/// Operating Mode(11) values.
enum class OperatingMode : std::uint8_t {
  kCurrent = 0,
  kVelocity = 1,
  kPosition = 3,
  kExtendedPosition = 4,
  kCurrentBasedPosition = 5,
  kPwm = 16,
};
[[nodiscard]] const char* toString(OperatingMode mode) noexcept;

/// Line rate [bit/s] of a Baud Rate(8) value; empty for values outside 0..7.
[[nodiscard]] std::optional<std::uint32_t> baudRateFromValue(std::uint8_t value) noexcept;
/// Baud Rate(8) value of a line rate; empty when the rate is not one of the table.
[[nodiscard]] std::optional<std::uint8_t> baudRateValue(std::uint32_t baud) noexcept;

/// Hardware Error Status(70) / Shutdown(63) bits.
enum class HardwareErrorBit : std::uint8_t {
  kInputVoltage = 0,
  kOverheating = 2,
  kMotorEncoder = 3,
  kElectricalShock = 4,
  kOverload = 5,
};
/// Default Shutdown(63) mask: overheating, electrical shock, overload.
inline constexpr std::uint8_t kDefaultShutdownMask = 52;
[[nodiscard]] constexpr std::uint8_t bitMask(HardwareErrorBit bit) noexcept {
  return static_cast<std::uint8_t>(1u << static_cast<unsigned>(bit));
}
/// Name of bit `bit` (0..7) of Hardware Error Status ("Overload Error", "unused bit 1", ...).
[[nodiscard]] const char* hardwareErrorBitName(unsigned bit) noexcept;
/// Names of all set bits, comma separated ("none" for 0). Setup/diagnostic tier: allocates.
[[nodiscard]] std::string describeHardwareError(std::uint8_t status);

// ---------------------------------------------------------------------------------------------
// Units (SI inside, device units only at the boundary).

/// Current [A] per LSB of Goal/Present Current and Current Limit.
inline constexpr double kAmpsPerCurrentLsb = 2.69e-3;
/// Angle [rad] per pulse of Present/Goal Position (4096 per revolution, 0.088°).
inline constexpr double kRadiansPerPulse = 2.0 * std::numbers::pi / 4096.0;
/// Angular velocity [rad/s] per LSB of Present/Goal Velocity (0.229 rpm).
inline constexpr double kRadPerSecondPerVelocityLsb = 0.229 * 2.0 * std::numbers::pi / 60.0;
/// Current Limit(38) factory default and maximum [LSB] (≈ 1.743 A).
inline constexpr std::int16_t kMaxCurrentLimitLsb = 648;
/// Return Delay Time(9) unit [s].
inline constexpr double kReturnDelayUnitSeconds = 2e-6;

[[nodiscard]] constexpr double currentFromLsb(std::int32_t lsb) noexcept {
  return static_cast<double>(lsb) * kAmpsPerCurrentLsb;
}
/// Nearest LSB, saturated to ±limit_lsb.
[[nodiscard]] std::int16_t currentToLsb(double amps,
                                        std::int16_t limit_lsb = kMaxCurrentLimitLsb) noexcept;
[[nodiscard]] constexpr double positionFromPulses(std::int32_t pulses) noexcept {
  return static_cast<double>(pulses) * kRadiansPerPulse;
}
/// Nearest pulse count, saturated to the int32 range.
[[nodiscard]] std::int32_t positionToPulses(double radians) noexcept;
[[nodiscard]] constexpr double velocityFromLsb(std::int32_t lsb) noexcept {
  return static_cast<double>(lsb) * kRadPerSecondPerVelocityLsb;
}
/// Nearest LSB, saturated to the int32 range.
[[nodiscard]] std::int32_t velocityToLsb(double rad_per_s) noexcept;

}  // namespace softshape::hw::xh430
