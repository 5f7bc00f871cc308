#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <numbers>

#include "softshape/hw/dynamixel/xh430.hpp"

namespace softshape::hw::xh430 {
namespace {

TEST(Xh430TableTest, ItemsAreSortedDisjointAndInsideTheTable) {
  for (std::size_t i = 0; i < kItems.size(); ++i) {
    const auto& it = kItems[i];
    EXPECT_TRUE(it.size == 1 || it.size == 2 || it.size == 4) << it.name;
    EXPECT_LE(it.address + it.size, kControlTableSize) << it.name;
    EXPECT_LE(it.min, it.max) << it.name;
    EXPECT_GE(it.default_value, it.min) << it.name;
    EXPECT_LE(it.default_value, it.max) << it.name;
    if (i > 0) {
      EXPECT_GE(it.address, kItems[i - 1].address + kItems[i - 1].size) << it.name;
    }
  }
}

TEST(Xh430TableTest, KeyItemsMatchTheEmanual) {
  struct Want {
    std::uint16_t address;
    std::uint8_t size;
    Access access;
    std::int32_t default_value;
  };
  const Want wants[] = {{kAddrModelNumber, 2, Access::kRead, 1000},
                        {kAddrBaudRate, 1, Access::kReadWrite, 1},
                        {kAddrReturnDelayTime, 1, Access::kReadWrite, 250},
                        {kAddrOperatingMode, 1, Access::kReadWrite, 3},
                        {kAddrCurrentLimit, 2, Access::kReadWrite, 648},
                        {kAddrVelocityLimit, 4, Access::kReadWrite, 130},
                        {kAddrShutdown, 1, Access::kReadWrite, 52},
                        {kAddrTorqueEnable, 1, Access::kReadWrite, 0},
                        {kAddrStatusReturnLevel, 1, Access::kReadWrite, 2},
                        {kAddrHardwareErrorStatus, 1, Access::kRead, 0},
                        {kAddrGoalCurrent, 2, Access::kReadWrite, 0},
                        {kAddrPresentCurrent, 2, Access::kRead, 0},
                        {kAddrPresentVelocity, 4, Access::kRead, 0},
                        {kAddrPresentPosition, 4, Access::kRead, 0}};
  for (const auto& w : wants) {
    const Item* it = findItem(w.address);
    ASSERT_NE(it, nullptr) << w.address;
    EXPECT_EQ(it->size, w.size) << it->name;
    EXPECT_EQ(it->access, w.access) << it->name;
    EXPECT_EQ(it->default_value, w.default_value) << it->name;
  }
  EXPECT_TRUE(findItem(kAddrGoalCurrent)->is_signed);
  EXPECT_TRUE(findItem(kAddrPresentPosition)->is_signed);
  EXPECT_EQ(findItem(kAddrGoalCurrent)->max, kMaxCurrentLimitLsb);
  // The state block is contiguous: 126 (2) + 128 (4) + 132 (4) = 10 bytes.
  EXPECT_EQ(kAddrPresentVelocity, kAddrPresentCurrent + 2);
  EXPECT_EQ(kAddrPresentPosition, kAddrPresentVelocity + 4);
  EXPECT_EQ(kStateBlockLength, 10);
  EXPECT_EQ(itemContaining(134), findItem(kAddrPresentPosition));
  EXPECT_EQ(itemContaining(14), nullptr);  // gap 14..19
  EXPECT_EQ(findItem(kAddrPresentPosition + 1), nullptr);
}

TEST(Xh430TableTest, BaudRateValues) {
  EXPECT_EQ(baudRateFromValue(1), 57'600u);
  EXPECT_EQ(baudRateFromValue(3), 1'000'000u);
  EXPECT_EQ(baudRateFromValue(6), 4'000'000u);
  EXPECT_EQ(baudRateFromValue(7), 4'500'000u);
  EXPECT_FALSE(baudRateFromValue(8).has_value());
  for (std::uint8_t v = 0; v < 8; ++v) EXPECT_EQ(baudRateValue(*baudRateFromValue(v)), v);
  EXPECT_FALSE(baudRateValue(1'500'000).has_value());
}

TEST(Xh430TableTest, HardwareErrorNames) {
  EXPECT_EQ(describeHardwareError(0), "none");
  EXPECT_EQ(describeHardwareError(bitMask(HardwareErrorBit::kOverload)), "Overload Error");
  EXPECT_EQ(describeHardwareError(kDefaultShutdownMask),
            "Overheating Error, Electrical Shock Error, Overload Error");
  EXPECT_EQ(describeHardwareError(0x09), "Input Voltage Error, Motor Encoder Error");
  EXPECT_EQ(bitMask(HardwareErrorBit::kOverload), 0x20);
}

TEST(Xh430UnitsTest, ConversionsMatchDatasheetUnits) {
  EXPECT_NEAR(currentFromLsb(648), 1.743, 1e-3);
  EXPECT_NEAR(positionFromPulses(4096), 2.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(positionFromPulses(1) * 180.0 / std::numbers::pi, 0.088, 1e-3);
  EXPECT_NEAR(velocityFromLsb(130) * 60.0 / (2.0 * std::numbers::pi), 29.77, 1e-2);
  EXPECT_NEAR(velocityFromLsb(1), 0.02398, 1e-5);
}

TEST(Xh430UnitsTest, RoundTripsAndSaturation) {
  for (std::int32_t lsb = -648; lsb <= 648; lsb += 7) {
    EXPECT_EQ(currentToLsb(currentFromLsb(lsb)), lsb);
  }
  EXPECT_EQ(currentToLsb(10.0), 648);
  EXPECT_EQ(currentToLsb(-10.0), -648);
  EXPECT_EQ(currentToLsb(1.0, 100), 100);
  EXPECT_EQ(currentToLsb(std::nan("")), 0);
  for (std::int32_t p : {-1'000'000, -4096, -1, 0, 1, 2047, 123'456}) {
    EXPECT_EQ(positionToPulses(positionFromPulses(p)), p);
    EXPECT_EQ(velocityToLsb(velocityFromLsb(p)), p);
  }
  EXPECT_EQ(positionToPulses(1e30), std::numeric_limits<std::int32_t>::max());
}

TEST(Xh430TableTest, ModeNames) {
  EXPECT_STREQ(toString(OperatingMode::kCurrent), "Current Control");
  EXPECT_EQ(static_cast<int>(OperatingMode::kPwm), 16);
}

}  // namespace
}  // namespace softshape::hw::xh430
