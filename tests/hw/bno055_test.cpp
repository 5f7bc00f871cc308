// Bno055 driver against the VirtualBno055 emulator over a real pseudo-terminal. Device time runs on
// a FakeClock shared by driver and emulator, so fusion samples and mode switches are deterministic.

#include "softshape/hw/bno055/bno055.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <gtest/gtest.h>
#include <memory>
#include <mutex>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "softshape/core/clock.hpp"
#include "softshape/hw/emulators/bno055_emulator.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"
#include "softshape/hw/serial/pseudo_terminal.hpp"

#include "softshape_testing.hpp"

namespace softshape::hw {
namespace {

using bno055::OperatingMode;
using bno055::Register;
using namespace std::chrono_literals;

constexpr double kLsb = 1.0 / bno055::kQuaternionLsbPerUnit;

/// Max coefficient difference after aligning the sign (q and -q are the same rotation).
double quaternionDistance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double plus = (a.coeffs() - b.coeffs()).cwiseAbs().maxCoeff();
  const double minus = (a.coeffs() + b.coeffs()).cwiseAbs().maxCoeff();
  return std::min(plus, minus);
}

/// A time-varying orientation that records the last time it was sampled.
class SpinningSource {
 public:
  Eigen::Quaterniond at(Clock::TimePoint t) const {
    const double s = std::chrono::duration<double>(t.time_since_epoch()).count();
    return Eigen::Quaterniond(
        Eigen::AngleAxisd(0.4 + 1.7 * s, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()));
  }
  OrientationSource function() {
    return [this](Clock::TimePoint t) {
      last_ns_.store(t.time_since_epoch().count());
      return at(t);
    };
  }
  Eigen::Quaterniond lastSample() const {
    return at(Clock::TimePoint(Clock::Duration(last_ns_.load())));
  }

 private:
  std::atomic<Clock::Duration::rep> last_ns_{-1};
};

struct Rig {
  explicit Rig(VirtualBno055Config emu_config = fastBootConfig(), Bno055Config imu_config = {}) {
    clock.set(Clock::TimePoint(1s));
    auto e = VirtualBno055::create(clock, source.function(), emu_config);
    if (!e) throw SetupError(e.error().message);
    emulator = std::move(*e);
    auto p = PosixSerialPort::open(emulator->devicePath(), bno055::kBaudRate);
    if (!p) throw SetupError(p.error().message);
    port = std::move(*p);
    imu_config.port_name = emulator->devicePath();
    imu_config.reply_timeout = 100ms;  // generous: a loaded 2-core machine must not flake
    imu = std::make_unique<Bno055>(*port, clock, imu_config);
  }
  static VirtualBno055Config fastBootConfig() {
    VirtualBno055Config c;
    c.boot_time = 20ms;
    c.calibration = {3, 2, 1, 0};
    return c;
  }

  FakeClock clock;
  SpinningSource source;
  std::unique_ptr<VirtualBno055> emulator;
  std::unique_ptr<PosixSerialPort> port;
  std::unique_ptr<Bno055> imu;
};

TEST(Bno055Driver, SetupEntersNdofAndQuaternionMatchesTheSource) {
  Rig rig;
  const Status s = rig.imu->setup();
  ASSERT_TRUE(s) << s.message();
  EXPECT_TRUE(rig.imu->isReady());
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kNdof);

  for (int i = 0; i < 5; ++i) {
    const QuaternionReading r = rig.imu->readQuaternion();
    ASSERT_EQ(r.status, IoStatus::kOk) << toString(r.status);
    EXPECT_FALSE(r.stale);
    EXPECT_NEAR(r.orientation.norm(), 1.0, 1e-12);
    EXPECT_LE(quaternionDistance(r.orientation, rig.source.lastSample()), kLsb);
    rig.clock.advance(10ms);
  }
  bno055::CalibrationStatus calib;
  ASSERT_EQ(rig.imu->readCalibration(calib), IoStatus::kOk);
  EXPECT_EQ(calib, (bno055::CalibrationStatus{3, 2, 1, 0}));
  EXPECT_EQ(rig.imu->counters().retries, 0U);
  EXPECT_EQ(rig.imu->counters().timeouts, 0U);
}

TEST(Bno055Driver, ImuModeIsSelectable) {
  Bno055Config cfg;
  cfg.mode = OperatingMode::kImu;
  Rig rig(Rig::fastBootConfig(), cfg);
  ASSERT_TRUE(rig.imu->setup());
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kImu);
  EXPECT_EQ(rig.imu->readQuaternion().status, IoStatus::kOk);
}

TEST(Bno055Driver, RefusesNonFusionModesAtSetup) {
  Bno055Config cfg;
  cfg.mode = OperatingMode::kAmg;
  Rig rig(Rig::fastBootConfig(), cfg);
  const Status s = rig.imu->setup();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("AMG (0x07) is not supported"), std::string::npos) << s.message();
}

TEST(Bno055Driver, ReportsStaleWhenPolledFasterThanTheFusionRate) {
  Rig rig;
  ASSERT_TRUE(rig.imu->setup());
  const QuaternionReading first = rig.imu->readQuaternion();
  ASSERT_EQ(first.status, IoStatus::kOk);
  // Device time does not move: the chip still holds the same fusion sample.
  for (int i = 0; i < 3; ++i) {
    const QuaternionReading again = rig.imu->readQuaternion();
    EXPECT_EQ(again.status, IoStatus::kStale);
    EXPECT_TRUE(again.stale);
    EXPECT_TRUE(again.orientation.coeffs().isApprox(first.orientation.coeffs()));
  }
  EXPECT_EQ(rig.emulator->stats().fusion_samples, 1U);  // the source is sampled at 100 Hz only
  rig.clock.advance(3ms);  // still inside the same 10 ms period? not necessarily: do not assert
  (void)rig.imu->readQuaternion();
  rig.clock.advance(10ms);  // crosses exactly one more fusion period
  const QuaternionReading fresh = rig.imu->readQuaternion();
  EXPECT_EQ(fresh.status, IoStatus::kOk);
  EXPECT_FALSE(fresh.stale);
  EXPECT_GT(quaternionDistance(fresh.orientation, first.orientation), 10 * kLsb);
  EXPECT_GE(rig.imu->counters().stale_reads, 3U);
  EXPECT_EQ(rig.imu->counters().quaternion_reads, 6U);
}

TEST(Bno055Driver, RetriesBusOverRunUntilTheCommandGoesThrough) {
  Bno055Config cfg;
  cfg.max_retries = 10;
  Rig rig(Rig::fastBootConfig(), cfg);
  rig.emulator->setFaults({.over_run_probability = 0.3, .seed = 7});
  ASSERT_TRUE(rig.imu->setup());
  for (int i = 0; i < 30; ++i) {
    rig.clock.advance(10ms);
    const QuaternionReading r = rig.imu->readQuaternion();
    ASSERT_EQ(r.status, IoStatus::kOk) << i;
    EXPECT_LE(quaternionDistance(r.orientation, rig.source.lastSample()), kLsb);
  }
  const auto injected = rig.emulator->stats().over_runs;
  EXPECT_GT(injected, 0U);
  EXPECT_EQ(rig.imu->counters().retries, injected);
  EXPECT_EQ(rig.imu->counters().device_errors, 0U);
}

TEST(Bno055Driver, RetriesReceiveCharacterTimeout) {
  Bno055Config cfg;
  cfg.max_retries = 10;
  Rig rig(Rig::fastBootConfig(), cfg);
  ASSERT_TRUE(rig.imu->setup());
  rig.emulator->setFaults({.receive_timeout_probability = 0.3, .seed = 11});
  for (int i = 0; i < 20; ++i) {
    rig.clock.advance(10ms);
    ASSERT_EQ(rig.imu->readQuaternion().status, IoStatus::kOk) << i;
  }
  EXPECT_GT(rig.imu->counters().retries, 0U);
  EXPECT_EQ(rig.imu->counters().retries, rig.emulator->stats().receive_timeouts);
}

TEST(Bno055Driver, GivesUpAfterTheRetryBudgetWithTheDeviceStatus) {
  Bno055Config cfg;
  cfg.max_retries = 2;
  Rig rig(Rig::fastBootConfig(), cfg);
  ASSERT_TRUE(rig.imu->setup());
  rig.emulator->setFaults({.over_run_probability = 1.0});
  const QuaternionReading r = rig.imu->readQuaternion();
  EXPECT_EQ(r.status, IoStatus::kDeviceError);
  EXPECT_TRUE(r.stale);
  ASSERT_TRUE(rig.imu->lastDeviceStatus().has_value());
  EXPECT_EQ(*rig.imu->lastDeviceStatus(), bno055::ResponseStatus::kBusOverRunError);
  EXPECT_EQ(rig.imu->counters().retries, 2U);
  EXPECT_EQ(rig.emulator->stats().over_runs, 3U);
  EXPECT_EQ(rig.imu->counters().device_errors, 1U);
}

TEST(Bno055Driver, DroppedReplyIsATimeoutAndTheNextReadRecovers) {
  Rig rig;
  ASSERT_TRUE(rig.imu->setup());
  ASSERT_EQ(rig.imu->readQuaternion().status, IoStatus::kOk);
  const Eigen::Quaterniond before = rig.imu->readQuaternion().orientation;
  rig.emulator->setFaults({.drop_reply_probability = 1.0});
  rig.clock.advance(10ms);
  const QuaternionReading lost = rig.imu->readQuaternion();
  EXPECT_EQ(lost.status, IoStatus::kTimeout);
  EXPECT_TRUE(lost.stale);
  EXPECT_TRUE(lost.orientation.coeffs().isApprox(before.coeffs()));  // last good value kept
  EXPECT_EQ(rig.imu->counters().timeouts, 1U);
  rig.emulator->setFaults({});
  rig.clock.advance(10ms);
  const QuaternionReading back = rig.imu->readQuaternion();
  EXPECT_EQ(back.status, IoStatus::kOk);
  EXPECT_LE(quaternionDistance(back.orientation, rig.source.lastSample()), kLsb);
}

TEST(Bno055Driver, DetectsASilentResetAndSetupRecovers) {
  Rig rig;
  ASSERT_TRUE(rig.imu->setup());
  ASSERT_EQ(rig.imu->readQuaternion().status, IoStatus::kOk);

  rig.emulator->reset();  // brown-out: no replies while booting, then CONFIGMODE, zero outputs
  const QuaternionReading booting = rig.imu->readQuaternion();
  EXPECT_EQ(booting.status, IoStatus::kTimeout);
  EXPECT_FALSE(booting.device_reset);

  rig.clock.advance(20ms);  // boot over
  const QuaternionReading after = rig.imu->readQuaternion();
  EXPECT_EQ(after.status, IoStatus::kDeviceError);
  EXPECT_TRUE(after.device_reset);
  EXPECT_FALSE(rig.imu->isReady());
  EXPECT_EQ(rig.imu->counters().resets_detected, 1U);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kConfig);

  const Status again = rig.imu->setup();
  ASSERT_TRUE(again) << again.message();
  rig.clock.advance(10ms);
  const QuaternionReading ok = rig.imu->readQuaternion();
  EXPECT_EQ(ok.status, IoStatus::kOk);
  EXPECT_LE(quaternionDistance(ok.orientation, rig.source.lastSample()), kLsb);
}

TEST(Bno055Driver, SysTriggerResetGetsNoReplyAndSetupWaitsForTheChip) {
  Bno055Config cfg;
  cfg.reset_on_setup = true;
  cfg.chip_id_retry_period = 10ms;
  Rig rig(Rig::fastBootConfig(), cfg);
  const Status s = rig.imu->setup();
  ASSERT_TRUE(s) << s.message();
  EXPECT_EQ(rig.emulator->stats().resets, 1U);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kNdof);
  EXPECT_EQ(rig.imu->readQuaternion().status, IoStatus::kOk);
}

TEST(Bno055Driver, DeadDeviceTimesOutAtSetupWithAClearMessage) {
  auto pty = PseudoTerminal::open(bno055::kBaudRate);  // nobody answers on the master side
  ASSERT_TRUE(pty) << pty.error().message;
  auto port = PosixSerialPort::open((*pty)->slavePath(), bno055::kBaudRate);
  ASSERT_TRUE(port) << port.error().message;
  FakeClock clock;
  Bno055Config cfg;
  cfg.port_name = (*pty)->slavePath();
  cfg.chip_id_attempts = 3;
  cfg.reply_timeout = 20ms;
  Bno055 imu(**port, clock, cfg);
  const Status s = imu.setup();
  ASSERT_FALSE(s);
  const std::string& m = s.message();
  EXPECT_NE(m.find((*pty)->slavePath()), std::string::npos) << m;
  EXPECT_NE(m.find("CHIP_ID (0x00)"), std::string::npos) << m;
  EXPECT_NE(m.find("after 3 attempts"), std::string::npos) << m;
  EXPECT_NE(m.find("timeout"), std::string::npos) << m;
  EXPECT_EQ(imu.counters().timeouts, 3U);
  EXPECT_FALSE(imu.isReady());
  const QuaternionReading r = imu.readQuaternion();
  EXPECT_EQ(r.status, IoStatus::kTimeout);
}

TEST(Bno055Driver, AxisRemapIsWrittenInConfigModeAndApplied) {
  Bno055Config cfg;
  cfg.axis_remap = bno055::AxisRemap{0x21, 0x01};  // swap x/y, negate z: right-handed
  Rig rig(Rig::fastBootConfig(), cfg);
  ASSERT_TRUE(rig.imu->setup());
  const auto regs = rig.emulator->registers();
  EXPECT_EQ(regs[bno055::address(Register::kAxisMapConfig)], 0x21);
  EXPECT_EQ(regs[bno055::address(Register::kAxisMapSign)], 0x01);
  const QuaternionReading r = rig.imu->readQuaternion();
  ASSERT_EQ(r.status, IoStatus::kOk);
  const Eigen::Quaterniond expected =
      rig.source.lastSample() * Eigen::Quaterniond(bno055::axisRemapMatrix(*cfg.axis_remap));
  EXPECT_LE(quaternionDistance(r.orientation, expected), kLsb);
  EXPECT_GT(quaternionDistance(r.orientation, rig.source.lastSample()), 100 * kLsb);
}

TEST(Bno055Driver, RejectsAnInvalidAxisRemapBeforeTouchingTheDevice) {
  Bno055Config cfg;
  cfg.axis_remap = bno055::AxisRemap{0x00, 0x00};
  Rig rig(Rig::fastBootConfig(), cfg);
  const Status s = rig.imu->setup();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("axis remap config 0x00"), std::string::npos) << s.message();
  EXPECT_EQ(rig.imu->counters().transactions, 0U);
}

TEST(Bno055Emulator, ConfigRegistersAreWriteProtectedOutsideConfigMode) {
  Rig rig;
  ASSERT_TRUE(rig.imu->setup());
  const std::array<std::uint8_t, 1> v{0x21};
  EXPECT_EQ(rig.imu->writeRegisters(bno055::address(Register::kAxisMapConfig), v),
            IoStatus::kDeviceError);
  EXPECT_EQ(*rig.imu->lastDeviceStatus(), bno055::ResponseStatus::kRegmapWriteDisabled);
  EXPECT_EQ(rig.emulator->registers()[bno055::address(Register::kAxisMapConfig)],
            bno055::kDefaultAxisMapConfig);
}

TEST(Bno055Emulator, ModeSwitchTakesTable3_6TimeAndOutputsStartAtZero) {
  Rig rig;
  const std::array<std::uint8_t, 1> ndof{static_cast<std::uint8_t>(OperatingMode::kNdof)};
  ASSERT_EQ(rig.imu->writeRegisters(bno055::address(Register::kOprMode), ndof), IoStatus::kOk);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kConfig);
  std::array<std::uint8_t, 8> raw{};
  ASSERT_EQ(rig.imu->readRegisters(bno055::address(Register::kQuaData), raw), IoStatus::kOk);
  EXPECT_EQ(raw, (std::array<std::uint8_t, 8>{}));  // CONFIGMODE after reset: zero outputs
  rig.clock.advance(6ms);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kConfig);
  rig.clock.advance(1ms);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kNdof);
  ASSERT_EQ(rig.imu->readRegisters(bno055::address(Register::kQuaData), raw), IoStatus::kOk);
  EXPECT_NE(raw, (std::array<std::uint8_t, 8>{}));

  const std::array<std::uint8_t, 1> config{0x00};
  ASSERT_EQ(rig.imu->writeRegisters(bno055::address(Register::kOprMode), config), IoStatus::kOk);
  rig.clock.advance(18ms);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kNdof);
  rig.clock.advance(1ms);
  EXPECT_EQ(rig.emulator->operatingMode(), OperatingMode::kConfig);
}

/// Raw byte exchange with the emulator (no driver).
std::vector<std::uint8_t> exchange(SerialPort& port,
                                   std::vector<std::uint8_t> command,
                                   std::size_t expect,
                                   std::chrono::nanoseconds timeout = 1s) {
  port.flushInput();
  EXPECT_EQ(port.write(command), IoStatus::kOk);
  std::vector<std::uint8_t> got(expect);
  std::size_t have = 0;
  while (have < expect) {
    std::size_t n = 0;
    if (port.read(std::span(got).subspan(have), timeout, n) != IoStatus::kOk) break;
    have += n;
  }
  got.resize(have);
  return got;
}

TEST(Bno055Emulator, AnswersGoldenFramesAndProtocolErrors) {
  Rig rig;
  using Bytes = std::vector<std::uint8_t>;
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x00, 0x01}, 3), (Bytes{0xBB, 0x01, 0xA0}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x41, 0x02}, 4), (Bytes{0xBB, 0x02, 0x24, 0x00}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x00, 0x3B, 0x01, 0x01}, 2), (Bytes{0xEE, 0x01}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x3B, 0x01}, 3), (Bytes{0xBB, 0x01, 0x01}));
  EXPECT_EQ(exchange(*rig.port, {0x55}, 2), (Bytes{0xEE, 0x06}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x20, 0x00}, 2), (Bytes{0xEE, 0x09}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x00, 0x81}, 2), (Bytes{0xEE, 0x08}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x7F, 0x02}, 2), (Bytes{0xEE, 0x04}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x00, 0x00, 0x01, 0x12}, 2), (Bytes{0xEE, 0x05}));
  // A command cut short: after 30 ms without the next byte the receiver resets with EE 0A.
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01}, 2), (Bytes{0xEE, 0x0A}));
  EXPECT_EQ(exchange(*rig.port, {0xAA, 0x01, 0x00, 0x01}, 3), (Bytes{0xBB, 0x01, 0xA0}));
}

// Seeded random byte streams (bounded): the emulator never wedges; after its 30 ms receiver reset
// it answers a valid command again.
TEST(Bno055Emulator, SurvivesRandomBytesAndResynchronises) {
  VirtualBno055Config cfg = Rig::fastBootConfig();
  cfg.boot_time = 0ms;  // random bytes may hit SYS_TRIGGER.RST_SYS
  cfg.model_wire_time = false;
  Rig rig(cfg);
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int round = 0; round < 4; ++round) {
    std::vector<std::uint8_t> junk(256);
    for (auto& b : junk) b = static_cast<std::uint8_t>(byte(rng));
    junk[0] = bno055::kStartByte;
    ASSERT_EQ(rig.port->write(junk), IoStatus::kOk);
    // Drain the replies to the junk until the line has been quiet for longer than the emulator's
    // 30 ms receiver reset (a late one is tolerated by the retry loop below).
    std::array<std::uint8_t, 64> sink{};
    std::size_t n = 0;
    while (rig.port->read(sink, 60ms, n) == IoStatus::kOk && n > 0) {
    }
    bool answered = false;
    for (int attempt = 0; attempt < 20 && !answered; ++attempt) {
      const auto page = exchange(*rig.port, {0xAA, 0x00, 0x07, 0x01, 0x00}, 2, 100ms);
      const auto id = exchange(*rig.port, {0xAA, 0x01, 0x00, 0x01}, 3, 100ms);
      answered = page == std::vector<std::uint8_t>{0xEE, 0x01} &&
                 id == std::vector<std::uint8_t>{0xBB, 0x01, 0xA0};
    }
    EXPECT_TRUE(answered) << "round " << round;
  }
  EXPECT_GT(rig.emulator->stats().replies, 0U);
}

TEST(Bno055Emulator, SilentDeviceAnswersNothing) {
  Rig rig;
  rig.emulator->setResponding(false);
  std::array<std::uint8_t, 1> id{};
  EXPECT_EQ(rig.imu->readRegisters(0x00, id), IoStatus::kTimeout);
  rig.emulator->setResponding(true);
  EXPECT_EQ(rig.imu->readRegisters(0x00, id), IoStatus::kOk);
  EXPECT_EQ(id[0], bno055::kChipIdValue);
}

TEST(Bno055Driver, QuaternionReadDoesNotAllocate) {
  Rig rig;
  ASSERT_TRUE(rig.imu->setup());
  (void)rig.imu->readQuaternion();
  int ok = 0;
  testing::AllocationCounter allocations;
  for (int i = 0; i < 20; ++i) {
    rig.clock.advance(5ms);
    const QuaternionReading r = rig.imu->readQuaternion();
    ok += (r.status == IoStatus::kOk || r.status == IoStatus::kStale) ? 1 : 0;
  }
  EXPECT_EQ(allocations.count(), 0U);
  EXPECT_EQ(ok, 20);
}

/// Scripted transport: answers every write with the next canned reply.
class ScriptedPort final : public SerialPort {
 public:
  explicit ScriptedPort(std::deque<std::vector<std::uint8_t>> replies)
      : replies_(std::move(replies)) {}
  IoStatus write(std::span<const std::uint8_t> bytes) noexcept override {
    written.emplace_back(bytes.begin(), bytes.end());
    if (!replies_.empty()) {
      pending_ = replies_.front();
      replies_.pop_front();
    }
    return IoStatus::kOk;
  }
  IoStatus read(std::span<std::uint8_t> buffer,
                std::chrono::nanoseconds /*timeout*/,
                std::size_t& bytes_read) noexcept override {
    bytes_read = std::min(buffer.size(), pending_.size());
    std::copy_n(pending_.begin(), bytes_read, buffer.begin());
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(bytes_read));
    return bytes_read > 0 ? IoStatus::kOk : IoStatus::kTimeout;
  }
  void flushInput() noexcept override {}
  std::uint32_t baudRate() const noexcept override { return bno055::kBaudRate; }
  std::vector<std::vector<std::uint8_t>> written;

 private:
  std::deque<std::vector<std::uint8_t>> replies_;
  std::vector<std::uint8_t> pending_;
};

TEST(Bno055Driver, WrongChipIdNamesTheValueFoundAndExpected) {
  ScriptedPort port({{0xBB, 0x01, 0x12}});
  FakeClock clock;
  Bno055Config cfg;
  cfg.port_name = "/dev/ttyUSB7";
  Bno055 imu(port, clock, cfg);
  const Status s = imu.setup();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("/dev/ttyUSB7"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("CHIP_ID (0x00) reads 0x12, expected 0xA0"), std::string::npos)
      << s.message();
  ASSERT_EQ(port.written.size(), 1U);
  EXPECT_EQ(port.written[0], (std::vector<std::uint8_t>{0xAA, 0x01, 0x00, 0x01}));
}

TEST(Bno055Driver, MalformedReplyIsTypedAndCounted) {
  ScriptedPort port({{0xBB, 0x07, 0, 0, 0, 0, 0, 0, 0}, {0x42, 0x00}, {0xEE, 0x0C}});
  FakeClock clock;
  Bno055 imu(port, clock, {});
  EXPECT_EQ(imu.readQuaternion().status, IoStatus::kMalformed);
  EXPECT_EQ(imu.lastDecodeError(), bno055::DecodeError::kLengthMismatch);
  EXPECT_EQ(imu.readQuaternion().status, IoStatus::kMalformed);
  EXPECT_EQ(imu.lastDecodeError(), bno055::DecodeError::kBadStartByte);
  EXPECT_EQ(imu.readQuaternion().status, IoStatus::kMalformed);
  EXPECT_EQ(imu.lastDecodeError(), bno055::DecodeError::kUnknownStatusCode);
  EXPECT_EQ(imu.counters().malformed, 3U);
}

TEST(Bno055Driver, NonUnitQuaternionIsRejected) {
  // w = 0.25 only: norm 0.25 is not a fused quaternion.
  ScriptedPort port({{0xBB, 0x08, 0x00, 0x10, 0, 0, 0, 0, 0, 0}});
  FakeClock clock;
  Bno055 imu(port, clock, {});
  const QuaternionReading r = imu.readQuaternion();
  EXPECT_EQ(r.status, IoStatus::kMalformed);
  EXPECT_TRUE(r.stale);
}

/// Two IMUs rotating about z at different rates; records how far it was advanced.
class TurntablePlant final : public VirtualPlant {
 public:
  std::size_t motorCount() const noexcept override { return 0; }
  std::size_t imuCount() const noexcept override { return 2; }
  void setCommandedCurrent(std::size_t /*motor*/, double /*current_a*/) noexcept override {}
  void advanceTo(double t_s) noexcept override {
    const std::lock_guard lock(mutex_);
    t_s_ = std::max(t_s_, t_s);
  }
  MotorSample motorSample(std::size_t /*motor*/) const noexcept override { return {}; }
  Quaternion imuOrientation(std::size_t imu) const noexcept override {
    const std::lock_guard lock(mutex_);
    return orientationAt(imu, t_s_);
  }
  static Quaternion orientationAt(std::size_t imu, double t_s) {
    const double rate = imu == 0 ? 0.5 : -1.5;
    return Quaternion(Eigen::AngleAxisd(0.1 + rate * t_s, Eigen::Vector3d::UnitZ()));
  }
  double time() const {
    const std::lock_guard lock(mutex_);
    return t_s_;
  }

 private:
  mutable std::mutex mutex_;
  double t_s_{0.0};
};

TEST(Bno055Emulator, FollowsTheVirtualPlantImuOrientation) {
  FakeClock clock;
  clock.set(Clock::TimePoint(5s));
  TurntablePlant plant;
  VirtualBno055Config emu_cfg;
  emu_cfg.boot_time = 0ms;
  auto emu = VirtualBno055::create(clock, plantOrientationSource(plant, 1, clock.now()), emu_cfg);
  ASSERT_TRUE(emu) << emu.error().message;
  auto port = PosixSerialPort::open((*emu)->devicePath(), bno055::kBaudRate);
  ASSERT_TRUE(port) << port.error().message;
  Bno055Config cfg;
  cfg.reply_timeout = 100ms;
  Bno055 imu(**port, clock, cfg);
  ASSERT_TRUE(imu.setup());
  for (int i = 0; i < 4; ++i) {
    clock.advance(10ms);
    const QuaternionReading r = imu.readQuaternion();
    ASSERT_EQ(r.status, IoStatus::kOk);
    EXPECT_GT(plant.time(), 0.0);
    EXPECT_LE(quaternionDistance(r.orientation, TurntablePlant::orientationAt(1, plant.time())),
              kLsb);
    EXPECT_GT(quaternionDistance(r.orientation, TurntablePlant::orientationAt(0, plant.time())),
              100 * kLsb);
  }
}

}  // namespace
}  // namespace softshape::hw
