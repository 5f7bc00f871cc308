// The per-tick device calls allocate nothing after set-up: heap allocations of the calling thread
// only (the emulator threads allocate as they like) around DynamixelBus sync cycles against the
// virtual bus and Bno055 quaternion reads against the virtual BNO055, with and without faults.

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstdint>
#include <gtest/gtest.h>
#include <memory>
#include <thread>
#include <vector>

#include "softshape/core/clock.hpp"
#include "softshape/hw/bno055/bno055.hpp"
#include "softshape/hw/dynamixel/dynamixel_bus.hpp"
#include "softshape/hw/emulators/bno055_emulator.hpp"
#include "softshape/hw/emulators/virtual_dynamixel_bus.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"

#include "softshape_testing.hpp"

namespace softshape::hw {
namespace {

using namespace std::chrono_literals;
using softshape::testing::ThreadAllocationCounter;

TEST(ThreadAllocationCounterTest, CountsThisThreadOnly) {
  std::vector<int>* other = nullptr;
  std::thread worker;  // constructed before the counter: std::thread allocates its state here
  {
    ThreadAllocationCounter counter;
    worker = std::thread([&other] { other = new std::vector<int>(100); });
    const std::uint64_t after_spawn = counter.count();
    worker.join();
    EXPECT_EQ(counter.count(), after_spawn);  // the worker's two allocations are not ours
    auto mine = std::make_unique<int>(7);
    auto aligned = std::make_unique<Eigen::Quaterniond>(Eigen::Quaterniond::Identity());
    EXPECT_EQ(counter.count(), after_spawn + 2) << *mine << aligned->w();
  }
  delete other;
}

/// Four motors that do not move.
class StillPlant final : public VirtualPlant {
 public:
  std::size_t motorCount() const noexcept override { return 4; }
  std::size_t imuCount() const noexcept override { return 1; }
  void setCommandedCurrent(std::size_t, double) noexcept override {}
  void advanceTo(double) noexcept override {}
  MotorSample motorSample(std::size_t) const noexcept override { return {}; }
  Quaternion imuOrientation(std::size_t) const noexcept override { return Quaternion::Identity(); }
};

struct Bus {
  explicit Bus(bool fast_sync_read) {
    VirtualDynamixelBusOptions o;
    for (std::uint8_t i = 0; i < 4; ++i) {
      VirtualMotorSpec m;
      m.id = static_cast<std::uint8_t>(i + 1);
      m.plant_motor = i;
      o.motors.push_back(m);
    }
    o.wire_baud = 1'000'000;
    auto e = VirtualDynamixelBus::create(plant, o);
    if (!e) throw SetupError(e.error().message);
    emulator = std::move(*e);
    auto p = PosixSerialPort::open(emulator->devicePath(), o.wire_baud);
    if (!p) throw SetupError(p.error().message);
    port = std::move(*p);
    DynamixelBusOptions bo;
    bo.ids = {1, 2, 3, 4};
    bo.reply_timeout = 100ms;  // a loaded machine must not turn replies into timeouts
    bo.late_reply_guard = 5ms;
    bo.retries = 0;
    bo.use_fast_sync_read = fast_sync_read;
    bus = std::make_unique<DynamixelBus>(*port, bo);
    const Status s = bus->checkAndConfigure(DynamixelMotorConfig{});
    if (!s) throw SetupError(s.message());
  }
  StillPlant plant;
  std::unique_ptr<VirtualDynamixelBus> emulator;
  std::unique_ptr<PosixSerialPort> port;
  std::unique_ptr<DynamixelBus> bus;
};

void expectAllocationFreeSyncCycles(bool fast_sync_read) {
  Bus rig(fast_sync_read);
  std::array<std::int16_t, 4> goal{10, -20, 30, -40};
  ASSERT_EQ(rig.bus->syncReadState(), IoStatus::kOk);
  int ok = 0;
  ThreadAllocationCounter counter;
  for (int tick = 0; tick < 100; ++tick) {
    goal[0] = static_cast<std::int16_t>(tick);
    ok += rig.bus->syncWriteGoalCurrents(goal) == IoStatus::kOk ? 1 : 0;
    ok += rig.bus->syncReadState() == IoStatus::kOk ? 1 : 0;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(ok, 200);
}

TEST(HotPathAllocation, DynamixelSyncWriteAndSyncRead) {
  expectAllocationFreeSyncCycles(false);
}

TEST(HotPathAllocation, DynamixelSyncWriteAndFastSyncRead) {
  expectAllocationFreeSyncCycles(true);
}

TEST(HotPathAllocation, DynamixelFaultPathsTimeoutsCrcGuardAndHardwareErrorRead) {
  Bus rig(false);
  std::array<std::int16_t, 4> goal{0, 0, 0, 0};
  ASSERT_EQ(rig.bus->syncReadState(), IoStatus::kOk);
  rig.emulator->dropNextReplies(2, 3);
  rig.emulator->corruptNextReplies(3, 3);
  rig.emulator->delayNextReplies(4, 150ms, 2);
  rig.emulator->injectHardwareError(1, xh430::HardwareErrorBit::kOverload);
  int failed = 0;
  ThreadAllocationCounter counter;
  for (int tick = 0; tick < 8; ++tick) {
    (void)rig.bus->syncWriteGoalCurrents(goal);
    failed += rig.bus->syncReadState() != IoStatus::kOk ? 1 : 0;
  }
  (void)rig.bus->torqueOff();
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GE(failed, 3);
  EXPECT_GE(rig.bus->counters().timeouts, 3u);
  EXPECT_GE(rig.bus->counters().crc_errors, 3u);
  EXPECT_NE(rig.bus->states()[0].hardware_error, 0);  // read after the Alert bit
}

TEST(HotPathAllocation, Bno055QuaternionReadsWithAndWithoutTimeouts) {
  FakeClock clock;
  clock.set(Clock::TimePoint(1s));
  VirtualBno055Config ec;
  ec.boot_time = 20ms;
  auto e = VirtualBno055::create(
      clock,
      [](Clock::TimePoint t) {  // turns, so that every fusion sample is new (not kStale)
        const double s = std::chrono::duration<double>(t.time_since_epoch()).count();
        return Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * s, Eigen::Vector3d::UnitZ()));
      },
      ec);
  ASSERT_TRUE(e) << e.error().message;
  auto p = PosixSerialPort::open((*e)->devicePath(), bno055::kBaudRate);
  ASSERT_TRUE(p) << p.error().message;
  Bno055Config c;
  c.reply_timeout = 100ms;
  c.late_reply_guard = 5ms;
  Bno055 imu(**p, clock, c);
  ASSERT_TRUE(imu.setup());
  ASSERT_EQ(imu.readQuaternion().status, IoStatus::kOk);
  int ok = 0;
  {
    ThreadAllocationCounter counter;
    for (int i = 0; i < 50; ++i) {
      clock.advance(10ms);
      const QuaternionReading r = imu.readQuaternion();
      ok += r.status == IoStatus::kOk ? 1 : 0;
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(ok, 50);
  (*e)->setFaults({.drop_reply_probability = 1.0});
  {
    ThreadAllocationCounter counter;
    for (int i = 0; i < 3; ++i) {
      clock.advance(10ms);
      EXPECT_EQ(imu.readQuaternion().status, IoStatus::kTimeout);
    }
    bno055::CalibrationStatus calib;
    (void)imu.readCalibration(calib);
    EXPECT_EQ(counter.count(), 0u);
  }
}

}  // namespace
}  // namespace softshape::hw
