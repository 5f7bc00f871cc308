// One BNO055 quaternion read (AA 01 20 08 -> BB 08 + 8 bytes) through a PosixSerialPort against the
// VirtualBno055 on a pseudo-terminal. Arg(1): the emulator adds the 115200-baud wire time of the
// 14 bytes (~1.22 ms); Arg(0): no wire time (driver + pty + emulator thread overhead only).
// Fusion runs on the real clock at 100 Hz, so most back-to-back reads are kStale (still a full
// transaction on the wire).

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>
#include <chrono>
#include <memory>

#include "softshape/core/clock.hpp"
#include "softshape/hw/bno055/bno055.hpp"
#include "softshape/hw/emulators/bno055_emulator.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"

namespace {

using softshape::Clock;
using softshape::SteadyClock;
using softshape::hw::Bno055;
using softshape::hw::Bno055Config;
using softshape::hw::IoStatus;
using softshape::hw::PosixSerialPort;
using softshape::hw::VirtualBno055;
using softshape::hw::VirtualBno055Config;

void BM_Bno055ReadQuaternion(benchmark::State& state) {
  SteadyClock clock;
  VirtualBno055Config emu_cfg;
  emu_cfg.model_wire_time = state.range(0) != 0;
  emu_cfg.boot_time = std::chrono::milliseconds(0);
  const auto start = clock.now();
  auto emu = VirtualBno055::create(
      clock,
      [start](Clock::TimePoint t) {
        const double s = std::chrono::duration<double>(t - start).count();
        return Eigen::Quaterniond(Eigen::AngleAxisd(s, Eigen::Vector3d::UnitZ()));
      },
      emu_cfg);
  if (!emu) {
    state.SkipWithError(emu.error().message.c_str());
    return;
  }
  auto port = PosixSerialPort::open((*emu)->devicePath(), softshape::hw::bno055::kBaudRate);
  if (!port) {
    state.SkipWithError(port.error().message.c_str());
    return;
  }
  Bno055Config cfg;
  cfg.port_name = (*emu)->devicePath();
  cfg.reply_timeout = std::chrono::milliseconds(50);
  Bno055 imu(**port, clock, cfg);
  if (const auto s = imu.setup(); !s) {
    state.SkipWithError(s.message().c_str());
    return;
  }
  std::int64_t fresh = 0;
  std::int64_t failed = 0;
  for (auto _ : state) {
    const auto r = imu.readQuaternion();
    benchmark::DoNotOptimize(r.orientation);
    fresh += r.status == IoStatus::kOk ? 1 : 0;
    failed += (r.status != IoStatus::kOk && r.status != IoStatus::kStale) ? 1 : 0;
  }
  state.counters["fresh"] =
      benchmark::Counter(static_cast<double>(fresh), benchmark::Counter::kAvgIterations);
  state.counters["failed"] = static_cast<double>(failed);
}
BENCHMARK(BM_Bno055ReadQuaternion)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("wire_time")
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
