#include "softshape/hw/dynamixel/xh430.hpp"

#include <cmath>
#include <limits>

namespace softshape::hw::xh430 {

namespace {
constexpr Access R = Access::kRead;
constexpr Access RW = Access::kReadWrite;
constexpr std::int32_t kI32Min = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kI32Max = std::numeric_limits<std::int32_t>::max();
}  // namespace

// clang-format off
const std::array<Item, 58> kItems = {{
    {0, 2, R, false, 1000, 0, 65535, "Model Number"},
    {2, 4, R, false, 0, kI32Min, kI32Max, "Model Information"},
    {6, 1, R, false, 52, 0, 255, "Firmware Version"},
    {7, 1, RW, false, 1, 0, 252, "ID"},
    {8, 1, RW, false, 1, 0, 7, "Baud Rate"},
    {9, 1, RW, false, 250, 0, 254, "Return Delay Time"},
    {10, 1, RW, false, 0, 0, 5, "Drive Mode"},
    {11, 1, RW, false, 3, 0, 16, "Operating Mode"},
    {12, 1, RW, false, 255, 0, 255, "Secondary ID"},
    {13, 1, RW, false, 2, 1, 2, "Protocol Type"},
    {20, 4, RW, true, 0, -1044479, 1044479, "Homing Offset"},
    {24, 4, RW, false, 10, 0, 1023, "Moving Threshold"},
    {31, 1, RW, false, 80, 0, 100, "Temperature Limit"},
    {32, 2, RW, false, 160, 95, 160, "Max Voltage Limit"},
    {34, 2, RW, false, 95, 95, 160, "Min Voltage Limit"},
    {36, 2, RW, false, 885, 0, 885, "PWM Limit"},
    {38, 2, RW, false, 648, 0, 648, "Current Limit"},
    {44, 4, RW, false, 130, 0, 1023, "Velocity Limit"},
    {48, 4, RW, false, 4095, 0, 4095, "Max Position Limit"},
    {52, 4, RW, false, 0, 0, 4095, "Min Position Limit"},
    {63, 1, RW, false, 52, 0, 255, "Shutdown"},
    {64, 1, RW, false, 0, 0, 1, "Torque Enable"},
    {65, 1, RW, false, 0, 0, 1, "LED"},
    {68, 1, RW, false, 2, 0, 2, "Status Return Level"},
    {69, 1, R, false, 0, 0, 1, "Registered Instruction"},
    {70, 1, R, false, 0, 0, 255, "Hardware Error Status"},
    {76, 2, RW, false, 1920, 0, 16383, "Velocity I Gain"},
    {78, 2, RW, false, 100, 0, 16383, "Velocity P Gain"},
    {80, 2, RW, false, 0, 0, 16383, "Position D Gain"},
    {82, 2, RW, false, 0, 0, 16383, "Position I Gain"},
    {84, 2, RW, false, 800, 0, 16383, "Position P Gain"},
    {88, 2, RW, false, 0, 0, 16383, "Feedforward 2nd Gain"},
    {90, 2, RW, false, 0, 0, 16383, "Feedforward 1st Gain"},
    {98, 1, RW, false, 0, 0, 127, "Bus Watchdog"},
    {100, 2, RW, true, 0, -885, 885, "Goal PWM"},
    {102, 2, RW, true, 0, -648, 648, "Goal Current"},
    {104, 4, RW, true, 0, -1023, 1023, "Goal Velocity"},
    {108, 4, RW, false, 0, 0, 32767, "Profile Acceleration"},
    {112, 4, RW, false, 0, 0, 32767, "Profile Velocity"},
    {116, 4, RW, true, 0, kI32Min, kI32Max, "Goal Position"},
    {120, 2, R, false, 0, 0, 32767, "Realtime Tick"},
    {122, 1, R, false, 0, 0, 1, "Moving"},
    {123, 1, R, false, 0, 0, 255, "Moving Status"},
    {124, 2, R, true, 0, -885, 885, "Present PWM"},
    {126, 2, R, true, 0, -32768, 32767, "Present Current"},
    {128, 4, R, true, 0, kI32Min, kI32Max, "Present Velocity"},
    {132, 4, R, true, 0, kI32Min, kI32Max, "Present Position"},
    {136, 4, R, true, 0, kI32Min, kI32Max, "Velocity Trajectory"},
    {140, 4, R, true, 0, kI32Min, kI32Max, "Position Trajectory"},
    {144, 2, R, false, 120, 0, 65535, "Present Input Voltage"},
    {146, 1, R, false, 30, 0, 255, "Present Temperature"},
    {147, 1, R, false, 0, 0, 255, "Backup Ready"},
    {168, 2, RW, false, 224, 0, 661, "Indirect Address 1"},
    {170, 2, RW, false, 225, 0, 661, "Indirect Address 2"},
    {172, 2, RW, false, 226, 0, 661, "Indirect Address 3"},
    {224, 1, RW, false, 0, 0, 255, "Indirect Data 1"},
    {225, 1, RW, false, 0, 0, 255, "Indirect Data 2"},
    {226, 1, RW, false, 0, 0, 255, "Indirect Data 3"},
}};
// clang-format on

const Item* findItem(std::uint16_t address) noexcept {
  for (const auto& item : kItems) {
    if (item.address == address) return &item;
  }
  return nullptr;
}

const Item* itemContaining(std::uint16_t address) noexcept {
  for (const auto& item : kItems) {
    if (address >= item.address && address < item.address + item.size) return &item;
  }
  return nullptr;
}

const char* toString(OperatingMode mode) noexcept {
  switch (mode) {
    case OperatingMode::kCurrent:
      return "Current Control";
    case OperatingMode::kVelocity:
      return "Velocity Control";
    case OperatingMode::kPosition:
      return "Position Control";
    case OperatingMode::kExtendedPosition:
      return "Extended Position Control";
    case OperatingMode::kCurrentBasedPosition:
      return "Current-based Position Control";
    case OperatingMode::kPwm:
      return "PWM Control";
  }
  return "unknown mode";
}

std::optional<std::uint32_t> baudRateFromValue(std::uint8_t value) noexcept {
  constexpr std::array<std::uint32_t, 8> kRates{
      9'600, 57'600, 115'200, 1'000'000, 2'000'000, 3'000'000, 4'000'000, 4'500'000};
  if (value >= kRates.size()) return std::nullopt;
  return kRates[value];
}

std::optional<std::uint8_t> baudRateValue(std::uint32_t baud) noexcept {
  for (std::uint8_t v = 0; v < 8; ++v) {
    if (baudRateFromValue(v) == baud) return v;
  }
  return std::nullopt;
}

const char* hardwareErrorBitName(unsigned bit) noexcept {
  switch (bit) {
    case 0:
      return "Input Voltage Error";
    case 2:
      return "Overheating Error";
    case 3:
      return "Motor Encoder Error";
    case 4:
      return "Electrical Shock Error";
    case 5:
      return "Overload Error";
    case 1:
      return "unused bit 1";
    case 6:
      return "unused bit 6";
    case 7:
      return "unused bit 7";
    default:
      return "no such bit";
  }
}

std::string describeHardwareError(std::uint8_t status) {
  if (status == 0) return "none";
  std::string out;
  for (unsigned bit = 0; bit < 8; ++bit) {
    if ((status & (1u << bit)) == 0) continue;
    if (!out.empty()) out += ", ";
    out += hardwareErrorBitName(bit);
  }
  return out;
}

namespace {
template <class T>
T roundSaturate(double x, double lo, double hi) noexcept {
  if (!(x == x)) return T{0};  // NaN
  const double r = std::round(x);
  if (r <= lo) return static_cast<T>(lo);
  if (r >= hi) return static_cast<T>(hi);
  return static_cast<T>(r);
}
}  // namespace

std::int16_t currentToLsb(double amps, std::int16_t limit_lsb) noexcept {
  const double lim = static_cast<double>(limit_lsb < 0 ? -limit_lsb : limit_lsb);
  return roundSaturate<std::int16_t>(amps / kAmpsPerCurrentLsb, -lim, lim);
}

std::int32_t positionToPulses(double radians) noexcept {
  return roundSaturate<std::int32_t>(radians / kRadiansPerPulse, kI32Min, kI32Max);
}

std::int32_t velocityToLsb(double rad_per_s) noexcept {
  return roundSaturate<std::int32_t>(rad_per_s / kRadPerSecondPerVelocityLsb, kI32Min, kI32Max);
}

}  // namespace softshape::hw::xh430
