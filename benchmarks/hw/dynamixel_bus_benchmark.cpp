// Per-tick bus I/O time: one Sync Write of Goal Current plus one Sync Read (or Fast Sync Read) of
// the 10-byte state block for 4 motors, through a real pseudo-terminal against VirtualDynamixelBus
// with wire time modelled at the given baud rate (docs/performance.md). Wall-clock time per tick.
//
// Arguments: baud rate [bit/s], fast sync read (0/1), Return Delay Time [2 µs].

#include <array>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "softshape/hw/dynamixel/dynamixel_bus.hpp"
#include "softshape/hw/emulators/virtual_dynamixel_bus.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"

namespace {

using namespace softshape;
using namespace softshape::hw;

/// Motors that hold still and report the commanded current.
class StillPlant final : public VirtualPlant {
 public:
  std::size_t motorCount() const noexcept override { return 4; }
  std::size_t imuCount() const noexcept override { return 0; }
  void setCommandedCurrent(std::size_t motor, double current_a) noexcept override {
    std::lock_guard lock(mutex_);
    samples_[motor].current_a = current_a;
  }
  void advanceTo(double) noexcept override {}
  MotorSample motorSample(std::size_t motor) const noexcept override {
    std::lock_guard lock(mutex_);
    return samples_[motor];
  }
  Quaternion imuOrientation(std::size_t) const noexcept override { return Quaternion::Identity(); }

 private:
  mutable std::mutex mutex_;
  std::array<MotorSample, 4> samples_{};
};

void BM_DynamixelTick(benchmark::State& state) {
  const auto baud = static_cast<std::uint32_t>(state.range(0));
  const bool fast = state.range(1) != 0;
  const auto rdt = static_cast<std::uint8_t>(state.range(2));
  StillPlant plant;
  VirtualDynamixelBusOptions emu_options;
  for (std::uint8_t i = 0; i < 4; ++i) {
    VirtualMotorSpec m;
    m.id = static_cast<std::uint8_t>(i + 1);
    m.plant_motor = i;
    emu_options.motors.push_back(m);
  }
  emu_options.wire_baud = baud;
  auto emu = VirtualDynamixelBus::create(plant, emu_options);
  if (!emu) {
    state.SkipWithError(emu.error().message.c_str());
    return;
  }
  auto port = PosixSerialPort::open(emu.value()->devicePath(), baud);
  if (!port) {
    state.SkipWithError(port.error().message.c_str());
    return;
  }
  DynamixelBusOptions options;
  options.ids = {1, 2, 3, 4};
  options.reply_timeout = std::chrono::milliseconds(20);
  options.retries = 2;
  options.use_fast_sync_read = fast;
  DynamixelBus bus(*port.value(), options);
  DynamixelMotorConfig config;
  config.return_delay_time = rdt;
  if (const Status s = bus.checkAndConfigure(config); !s) {
    state.SkipWithError(s.message().c_str());
    return;
  }
  std::array<std::int16_t, 4> goal{10, -10, 20, -20};
  std::uint64_t failures = 0;
  for (auto _ : state) {
    if (bus.syncWriteGoalCurrents(goal) != IoStatus::kOk) ++failures;
    if (bus.syncReadState() != IoStatus::kOk) ++failures;
    benchmark::DoNotOptimize(bus.states().data());
  }
  const double wire_bytes = fast ? 26.0 + 18.0 + 64.0 : 26.0 + 18.0 + 84.0;
  state.counters["wire_us"] =
      10.0 * wire_bytes / static_cast<double>(baud) * 1e6 + (fast ? 1.0 : 4.0) * rdt * 2.0;
  state.counters["failures"] = static_cast<double>(failures);
}

BENCHMARK(BM_DynamixelTick)
    ->ArgNames({"baud", "fast", "rdt"})
    ->Args({1'000'000, 0, 0})
    ->Args({4'000'000, 0, 0})
    ->Args({1'000'000, 1, 0})
    ->Args({4'000'000, 1, 0})
    ->Args({1'000'000, 0, 250})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
