// Drivers against emulators whose replies come later than the driver's reply timeout (USB latency):
// every transaction may time out, but no reply may ever be taken for the answer to a later request.

#include <array>
#include <chrono>
#include <cstdint>
#include <gtest/gtest.h>
#include <memory>
#include <string>

#include "softshape/core/clock.hpp"
#include "softshape/hw/bno055/bno055.hpp"
#include "softshape/hw/dynamixel/dynamixel_bus.hpp"
#include "softshape/hw/dynamixel/xh430.hpp"
#include "softshape/hw/emulators/bno055_emulator.hpp"
#include "softshape/hw/emulators/virtual_dynamixel_bus.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"

namespace softshape::hw {
namespace {

using namespace std::chrono_literals;

/// One motor that does not move.
class StillPlant final : public VirtualPlant {
 public:
  std::size_t motorCount() const noexcept override { return 1; }
  std::size_t imuCount() const noexcept override { return 0; }
  void setCommandedCurrent(std::size_t, double) noexcept override {}
  void advanceTo(double) noexcept override {}
  MotorSample motorSample(std::size_t) const noexcept override { return {}; }
  Quaternion imuOrientation(std::size_t) const noexcept override { return Quaternion::Identity(); }
};

// The emulator answers 15 ms (+ 0.5 ms return delay + wire time) after each request; the driver's
// deadline is 10 ms + its allowance (≈ 0.7 ms), so with one retry the late reply of the first
// attempt lands in the middle of the retry's window, 5 ms away from either edge. The guard covers
// the late window with room for a loaded test machine, where the emulator thread may wake up late.
constexpr auto kLatency = 15ms;
constexpr auto kTimeout = 10ms;
constexpr auto kGuard = 100ms;

struct LateBus {
  LateBus() {
    VirtualDynamixelBusOptions o;
    o.motors = {VirtualMotorSpec{}};  // ID 1
    o.wire_baud = 1'000'000;
    o.usb_latency = kLatency;
    auto e = VirtualDynamixelBus::create(plant, o);
    if (!e) throw SetupError(e.error().message);
    emulator = std::move(*e);
    auto p = PosixSerialPort::open(emulator->devicePath(), o.wire_baud);
    if (!p) throw SetupError(p.error().message);
    port = std::move(*p);
    DynamixelBusOptions bo;
    bo.ids = {1};
    bo.reply_timeout = kTimeout;
    bo.retries = 1;
    bo.late_reply_guard = kGuard;
    bus = std::make_unique<DynamixelBus>(*port, bo);
  }
  StillPlant plant;
  std::unique_ptr<VirtualDynamixelBus> emulator;
  std::unique_ptr<PosixSerialPort> port;
  std::unique_ptr<DynamixelBus> bus;
};

TEST(LateReplies, DynamixelSetupRefusesWithATimeoutInsteadOfAMisreadItem) {
  LateBus rig;
  const Status s = rig.bus->checkAndConfigure(DynamixelMotorConfig{});
  ASSERT_FALSE(s);
  // Normally the ping already fails. On a machine so loaded that the emulator thread wakes more
  // than the guard late, the first attempt's ping reply can still pass for the retry's (a ping
  // reply carries nothing to tell them apart); then the next read fails. Either way set-up refuses
  // with a timeout, never with an item read as another (the Baud Rate value taken for Hardware
  // Error Status, the failure this guards against).
  EXPECT_EQ(s.message().rfind("motor ID 1: ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("timeout"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find("Hardware Error"), std::string::npos) << s.message();
}

TEST(LateReplies, DynamixelReadsNeverReturnTheValueOfAnotherItem) {
  LateBus rig;
  // Baud Rate(8) = 3 (1 Mbps), Hardware Error Status(70) = 0, Return Delay Time(9) = 250.
  const std::array<std::uint16_t, 4> items{xh430::kAddrBaudRate,
                                           xh430::kAddrHardwareErrorStatus,
                                           xh430::kAddrReturnDelayTime,
                                           xh430::kAddrBaudRate};
  for (const std::uint16_t address : items) {
    std::array<std::uint8_t, 1> v{0xFF};
    const IoStatus st = rig.bus->read(1, address, v);
    const auto truth = rig.emulator->readItem(1, address, 1);
    if (st == IoStatus::kOk) {
      EXPECT_EQ(v[0], truth) << "item " << address << " took the reply to another request";
    } else {
      EXPECT_EQ(st, IoStatus::kTimeout) << "item " << address << ": " << toString(st);
    }
  }
}

TEST(LateReplies, Bno055ReadsNeverReturnTheValueOfAnotherRegister) {
  FakeClock clock;  // device time; the port's reply waits are real time
  clock.set(Clock::TimePoint(1s));
  VirtualBno055Config ec;
  ec.boot_time = 20ms;
  auto e = VirtualBno055::create(clock, {}, ec);
  ASSERT_TRUE(e) << e.error().message;
  auto p = PosixSerialPort::open((*e)->devicePath(), bno055::kBaudRate);
  ASSERT_TRUE(p) << p.error().message;
  Bno055Config c;
  c.reply_timeout = kTimeout;
  c.late_reply_guard = kGuard;
  Bno055 imu(**p, clock, c);
  ASSERT_TRUE(imu.setup());
  (*e)->setReplyLatency(kLatency);
  // CHIP_ID 0xA0, ACC_ID 0xFB, MAG_ID 0x32, GYR_ID 0x0F: one byte each, all different.
  const std::array<std::uint8_t, 6> regs{0x00, 0x01, 0x02, 0x03, 0x00, 0x02};
  const auto truth = (*e)->registers();
  int timeouts = 0;
  for (const std::uint8_t r : regs) {
    std::array<std::uint8_t, 1> v{0x55};
    const IoStatus st = imu.readRegisters(r, v);
    if (st == IoStatus::kOk) {
      EXPECT_EQ(v[0], truth[r]) << "register " << int{r} << " took the reply to another command";
    } else {
      EXPECT_EQ(st, IoStatus::kTimeout) << "register " << int{r} << ": " << toString(st);
      ++timeouts;
    }
  }
  EXPECT_GE(timeouts, 1);
  // Back to a prompt chip: after the guard the driver reads the right registers again.
  (*e)->setReplyLatency(0ns);
  for (const std::uint8_t r : regs) {
    std::array<std::uint8_t, 1> v{0x55};
    ASSERT_EQ(imu.readRegisters(r, v), IoStatus::kOk) << "register " << int{r};
    EXPECT_EQ(v[0], truth[r]) << "register " << int{r};
  }
}

}  // namespace
}  // namespace softshape::hw
