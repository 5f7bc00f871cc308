// Reply deadlines, retries and the late-reply guard of DynamixelBus and Bno055, on a FakeClock with
// an in-memory port: exact times, no wall time, and a late reply never taken for a later request.

#include <array>
#include <chrono>
#include <cstdint>
#include <gtest/gtest.h>
#include <map>
#include <vector>

#include "softshape/core/clock.hpp"
#include "softshape/hw/bno055/bno055.hpp"
#include "softshape/hw/bno055/bno055_protocol.hpp"
#include "softshape/hw/dynamixel/dynamixel_bus.hpp"
#include "softshape/hw/dynamixel/dynamixel_protocol.hpp"
#include "softshape/hw/dynamixel/xh430.hpp"

#include "fake_clock_port.hpp"

namespace softshape::hw {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;
using fakes::FakeClockPort;

constexpr std::uint32_t kBaud = 1'000'000;  // 10 µs per byte

Bytes status(std::uint8_t id, std::uint8_t err, const Bytes& params) {
  Bytes out(dxl::maxStatusPacketSize(params.size()));
  out.resize(dxl::encodeStatus(id, err, params, out));
  return out;
}

/// Answers pings and reads of one XH430 like the motor would, `latency` after each request.
struct FakeMotor {
  std::uint8_t id{1};
  std::map<std::uint16_t, std::uint8_t> table{{xh430::kAddrBaudRate, 3},
                                              {xh430::kAddrHardwareErrorStatus, 0},
                                              {xh430::kAddrReturnDelayTime, 250}};
  Clock::Duration latency{0};
  int requests{0};

  void attach(FakeClockPort& port) {
    port.on_write = [this, &port](const Bytes& req) {
      ++requests;
      Bytes params(dxl::kMaxPacketSize);
      const auto d = dxl::decodeInstruction(req, params);
      if (!d.ok() || d.id != id) return;
      if (d.instruction == 0x01) {  // ping
        port.deliver(latency, status(id, 0, {0xE8, 0x03, 52}));
      } else if (d.instruction == 0x02) {  // read
        const std::uint16_t address = dxl::getU16(params, 0);
        const std::uint16_t length = dxl::getU16(params, 2);
        Bytes data;
        for (std::uint16_t i = 0; i < length; ++i) data.push_back(table[address + i]);
        port.deliver(latency, status(id, 0, data));
      } else if (d.instruction == 0x03) {  // write
        port.deliver(latency, status(id, 0, {}));
      }
    };
  }
};

DynamixelBusOptions busOptions(int retries, Clock::Duration timeout, Clock::Duration guard) {
  DynamixelBusOptions o;
  o.ids = {1};
  o.retries = retries;
  o.reply_timeout = timeout;
  o.late_reply_guard = guard;
  return o;
}

/// Wire time of request + reply at kBaud plus the return delay the driver assumes before
/// checkAndConfigure() (254 × 2 µs): the part of a deadline beyond reply_timeout.
Clock::Duration pingAllowance(std::size_t request_bytes) {
  const std::size_t reply_bytes = 3 + dxl::kStatusOverhead;
  return Clock::Duration(10 * (request_bytes + reply_bytes) * 1'000'000'000 / kBaud) +
         Clock::Duration(254 * 2000);
}

TEST(DynamixelBusTiming, UnansweredPingTimesOutAfterExactlyTheTimeoutPlusWireTime) {
  FakeClock clock;
  clock.set(Clock::TimePoint(5s));
  FakeClockPort port(clock, kBaud);
  DynamixelBus bus(port, busOptions(0, 3ms, 20ms), clock);
  std::uint16_t model = 0;
  std::uint8_t fw = 0;
  const Clock::TimePoint t0 = clock.now();
  EXPECT_EQ(bus.ping(1, model, fw), IoStatus::kTimeout);
  ASSERT_EQ(port.written.size(), 1u);
  EXPECT_EQ(port.written[0].at, t0);
  EXPECT_EQ(clock.now() - t0, 3ms + pingAllowance(port.written[0].bytes.size()));
  EXPECT_EQ(bus.counters().timeouts, 1u);
  EXPECT_EQ(bus.counters().retries, 0u);
}

TEST(DynamixelBusTiming, ATimeoutOfMinutesCostsNoWallTime) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  DynamixelBus bus(port, busOptions(1, std::chrono::minutes(10), std::chrono::minutes(1)), clock);
  std::array<std::uint8_t, 1> v{};
  const auto wall0 = std::chrono::steady_clock::now();
  EXPECT_EQ(bus.read(1, xh430::kAddrBaudRate, v), IoStatus::kTimeout);
  EXPECT_LT(std::chrono::steady_clock::now() - wall0, 1s);
  ASSERT_EQ(port.written.size(), 2u);
  const Clock::Duration t = port.written[1].at - port.written[0].at;
  EXPECT_GT(t, std::chrono::minutes(11));  // timeout + guard (+ wire time) on the fake clock
  EXPECT_LT(t, std::chrono::minutes(11) + 1ms);
}

TEST(DynamixelBusTiming, RetriesAsConfiguredEachAfterTheLateReplyGuard) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  DynamixelBus bus(port, busOptions(2, 3ms, 7ms), clock);
  std::uint16_t model = 0;
  std::uint8_t fw = 0;
  const Clock::TimePoint t0 = clock.now();
  EXPECT_EQ(bus.ping(1, model, fw), IoStatus::kTimeout);
  ASSERT_EQ(port.written.size(), 3u);
  const Clock::Duration attempt = 3ms + pingAllowance(port.written[0].bytes.size());
  EXPECT_EQ(port.written[1].at - t0, attempt + 7ms);
  EXPECT_EQ(port.written[2].at - t0, 2 * (attempt + 7ms));
  EXPECT_EQ(clock.now() - t0, 3 * attempt + 2 * 7ms);  // the last guard is waited by the next call
  EXPECT_EQ(port.written[1].bytes, port.written[0].bytes);
  EXPECT_EQ(bus.counters().retries, 2u);
  EXPECT_EQ(bus.counters().timeouts, 3u);
}

TEST(DynamixelBusTiming, RepliesWithinTheTimeoutAreAnsweredCorrectly) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  FakeMotor motor;
  motor.table[xh430::kAddrBaudRate] = 6;
  motor.latency = 2ms;
  motor.attach(port);
  DynamixelBus bus(port, busOptions(1, 3ms, 5ms), clock);
  std::array<std::uint8_t, 1> v{};
  ASSERT_EQ(bus.read(1, xh430::kAddrBaudRate, v), IoStatus::kOk);
  EXPECT_EQ(v[0], 6);
  ASSERT_EQ(bus.read(1, xh430::kAddrHardwareErrorStatus, v), IoStatus::kOk);
  EXPECT_EQ(v[0], 0);
  EXPECT_EQ(motor.requests, 2);
  EXPECT_EQ(bus.counters().stale_replies, 0u);
}

TEST(DynamixelBusTiming, AReplyLaterThanTheTimeoutIsNeverTakenForTheRetryOrTheNextRead) {
  // The motor answers 1 ms after the deadline; the guard (5 ms) covers that window.
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  FakeMotor motor;
  motor.table[xh430::kAddrBaudRate] = 6;
  DynamixelBus bus(port, busOptions(1, 3ms, 5ms), clock);
  std::array<std::uint8_t, 1> v{0xFF};
  motor.latency = 3ms + pingAllowance(10) + 1ms;
  motor.attach(port);
  EXPECT_EQ(bus.read(1, xh430::kAddrBaudRate, v), IoStatus::kTimeout);
  EXPECT_EQ(bus.counters().stale_replies, 1u);  // the first attempt's reply, during the guard
  v[0] = 0xFF;
  const IoStatus hw = bus.read(1, xh430::kAddrHardwareErrorStatus, v);
  EXPECT_EQ(hw, IoStatus::kTimeout);  // not kOk with the Baud Rate value 6
  EXPECT_EQ(v[0], 0xFF);
  EXPECT_EQ(bus.counters().stale_replies, 3u);
  EXPECT_EQ(bus.counters().retries, 2u);
  EXPECT_EQ(motor.requests, 4);
}

TEST(DynamixelBusTiming, ReplyWithAnotherLengthIsDiscardedAndTheRightOneTaken) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  port.on_write = [&](const Bytes&) {
    port.deliver(100us, status(1, 0, {0x00, 0x00}));  // an earlier 2-byte read's answer
    port.deliver(200us, status(2, 0, {0x05}));        // another motor
    port.deliver(300us, status(1, 0, {0x06}));
  };
  DynamixelBus bus(port, busOptions(0, 3ms, 5ms), clock);
  std::array<std::uint8_t, 1> v{};
  ASSERT_EQ(bus.read(1, xh430::kAddrBaudRate, v), IoStatus::kOk);
  EXPECT_EQ(v[0], 6);
  EXPECT_EQ(bus.counters().stale_replies, 2u);
}

TEST(DynamixelBusTiming, ARefusalWithoutDataIsADeviceErrorNotAStaleReply) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  const std::uint8_t access_error = 0x07;
  port.on_write = [&](const Bytes& req) {
    if (req[7] == 0x02) port.deliver(100us, status(1, access_error, {}));  // read refused
    if (req[7] == 0x82) {                                                  // sync read
      port.deliver(100us, status(1, access_error, {}));
      Bytes block(xh430::kStateBlockLength, 0);
      port.deliver(200us, status(2, 0, block));
    }
  };
  auto o = busOptions(0, 3ms, 5ms);
  o.ids = {1, 2};
  DynamixelBus bus(port, o, clock);
  std::array<std::uint8_t, 2> v{};
  EXPECT_EQ(bus.read(1, xh430::kAddrCurrentLimit, v), IoStatus::kDeviceError);
  EXPECT_EQ(bus.lastErrorByte(), access_error);
  EXPECT_EQ(bus.syncReadState(), IoStatus::kDeviceError);
  EXPECT_EQ(bus.states()[0].status, IoStatus::kDeviceError);
  EXPECT_EQ(bus.states()[0].error_byte, access_error);
  EXPECT_EQ(bus.states()[1].status, IoStatus::kOk);
  EXPECT_EQ(bus.counters().stale_replies, 0u);
  EXPECT_EQ(bus.counters().timeouts, 0u);
  EXPECT_EQ(bus.counters().device_errors, 2u);
}

Bytes stateReply(std::uint8_t id, std::int16_t current) {
  Bytes block(xh430::kStateBlockLength, 0);
  dxl::putU16(block, 0, static_cast<std::uint16_t>(current));
  return status(id, 0, block);
}

TEST(DynamixelBusTiming, SyncReadNeverTakesThePreviousTicksLateReply) {
  FakeClock clock;
  FakeClockPort port(clock, kBaud);
  int tick = 0;
  port.on_write = [&](const Bytes& req) {
    if (req[7] != 0x82) return;  // sync reads only
    ++tick;
    port.deliver(500us, stateReply(1, static_cast<std::int16_t>(10 * tick + 1)));
    // Tick 1: motor 2 answers at 2.8 ms, after the deadline (2.596 ms: 58 bytes of wire time,
    // 2 × 508 µs of return delay and the 1 ms timeout); tick 2: on time.
    port.deliver(tick == 1 ? 2800us : 600us,
                 stateReply(2, static_cast<std::int16_t>(10 * tick + 2)));
  };
  auto o = busOptions(0, 1ms, 10ms);
  o.ids = {1, 2};
  DynamixelBus bus(port, o, clock);
  EXPECT_EQ(bus.syncReadState(), IoStatus::kTimeout);
  EXPECT_EQ(bus.states()[0].current_lsb, 11);
  EXPECT_EQ(bus.states()[1].status, IoStatus::kTimeout);
  ASSERT_EQ(bus.syncReadState(), IoStatus::kOk);
  EXPECT_EQ(bus.states()[0].current_lsb, 21);
  EXPECT_EQ(bus.states()[1].current_lsb, 22);  // not 12, the first tick's late reply
  EXPECT_EQ(bus.counters().stale_replies, 1u);
}

// ---- BNO055 ----------------------------------------------------------------------------------

/// Answers BNO055 UART commands from a register file, `latency` after each command.
struct FakeBno055 {
  std::array<std::uint8_t, 0x80> regs{};
  Clock::Duration latency{0};
  int commands{0};
  FakeBno055() {
    regs[0x00] = 0xA0;
    regs[0x01] = 0xFB;
    regs[0x02] = 0x32;
    regs[0x03] = 0x0F;
  }
  void attach(FakeClockPort& port) {
    port.on_write = [this, &port](const Bytes& cmd) {
      ++commands;
      if (cmd.size() < 4 || cmd[0] != 0xAA) return;
      if (cmd[1] == 0x01) {
        Bytes r{0xBB, cmd[3]};
        for (std::size_t i = 0; i < cmd[3]; ++i) r.push_back(regs[cmd[2] + i]);
        port.deliver(latency, r);
      } else {
        for (std::size_t i = 0; i < cmd[3]; ++i) regs[cmd[2] + i] = cmd[4 + i];
        port.deliver(latency, {0xEE, 0x01});
      }
    };
  }
};

Bno055Config imuConfig(std::chrono::milliseconds timeout, std::chrono::milliseconds guard) {
  Bno055Config c;
  c.reply_timeout = timeout;
  c.late_reply_guard = guard;
  return c;
}

TEST(Bno055Timing, UnansweredReadTimesOutAfterExactlyTheReplyTimeout) {
  FakeClock clock;
  FakeClockPort port(clock, bno055::kBaudRate);
  Bno055 imu(port, clock, imuConfig(10ms, 20ms));
  std::array<std::uint8_t, 1> v{};
  const Clock::TimePoint t0 = clock.now();
  EXPECT_EQ(imu.readRegisters(0x00, v), IoStatus::kTimeout);
  EXPECT_EQ(clock.now() - t0, 10ms);
  EXPECT_EQ(imu.counters().timeouts, 1u);
  // The next command first waits out the guard.
  EXPECT_EQ(imu.readRegisters(0x00, v), IoStatus::kTimeout);
  ASSERT_EQ(port.written.size(), 2u);
  EXPECT_EQ(port.written[1].at - t0, 10ms + 20ms);
}

TEST(Bno055Timing, ReplyWithinTheTimeoutIsTaken) {
  FakeClock clock;
  FakeClockPort port(clock, bno055::kBaudRate);
  FakeBno055 chip;
  chip.latency = 8ms;
  chip.attach(port);
  Bno055 imu(port, clock, imuConfig(10ms, 5ms));
  std::array<std::uint8_t, 1> v{};
  for (std::uint8_t reg = 0; reg < 4; ++reg) {
    ASSERT_EQ(imu.readRegisters(reg, v), IoStatus::kOk);
    EXPECT_EQ(v[0], chip.regs[reg]);
  }
  EXPECT_EQ(imu.counters().stale_replies, 0u);
}

TEST(Bno055Timing, AReplyLaterThanTheTimeoutIsNeverTakenForTheNextCommand) {
  FakeClock clock;
  FakeClockPort port(clock, bno055::kBaudRate);
  FakeBno055 chip;
  chip.latency = 12ms;  // 2 ms after the deadline, within the 5 ms guard
  chip.attach(port);
  Bno055 imu(port, clock, imuConfig(10ms, 5ms));
  for (std::uint8_t reg = 0; reg < 4; ++reg) {
    std::array<std::uint8_t, 1> v{0x55};
    EXPECT_EQ(imu.readRegisters(reg, v), IoStatus::kTimeout) << "register " << int{reg};
    EXPECT_EQ(v[0], 0x55);
  }
  EXPECT_EQ(imu.counters().stale_replies, 3u);  // the fourth late reply is still on its way
  EXPECT_EQ(chip.commands, 4);
}

TEST(Bno055Timing, AStatusReplyToAReadAndADataReplyToAWriteAreDiscarded) {
  FakeClock clock;
  FakeClockPort port(clock, bno055::kBaudRate);
  int n = 0;
  port.on_write = [&](const Bytes&) {
    ++n;
    if (n == 1) {  // a read: a late EE 01 comes first
      port.deliver(1ms, {0xEE, 0x01});
      port.deliver(2ms, {0xBB, 0x01, 0xA0});
    } else {  // a write: a late BB reply comes first
      port.deliver(1ms, {0xBB, 0x02, 0x12, 0x34});
      port.deliver(2ms, {0xEE, 0x01});
    }
  };
  Bno055 imu(port, clock, imuConfig(10ms, 5ms));
  std::array<std::uint8_t, 1> v{};
  ASSERT_EQ(imu.readRegisters(0x00, v), IoStatus::kOk);
  EXPECT_EQ(v[0], 0xA0);
  const std::array<std::uint8_t, 1> page{0};
  EXPECT_EQ(imu.writeRegisters(0x07, page), IoStatus::kOk);
  EXPECT_EQ(imu.counters().stale_replies, 2u);
  EXPECT_EQ(imu.counters().malformed, 0u);
}

TEST(Bno055Timing, OverRunIsRetriedAsConfiguredWithoutAGuard) {
  FakeClock clock;
  FakeClockPort port(clock, bno055::kBaudRate);
  port.on_write = [&](const Bytes&) { port.deliver(1ms, {0xEE, 0x07}); };
  Bno055Config c = imuConfig(10ms, 5ms);
  c.max_retries = 3;
  Bno055 imu(port, clock, c);
  std::array<std::uint8_t, 1> v{};
  const Clock::TimePoint t0 = clock.now();
  EXPECT_EQ(imu.readRegisters(0x00, v), IoStatus::kDeviceError);
  ASSERT_EQ(port.written.size(), 4u);
  EXPECT_EQ(imu.counters().retries, 3u);
  EXPECT_EQ(clock.now() - t0, 4ms);  // each reply came: no guard between the attempts
}

}  // namespace
}  // namespace softshape::hw
