// Wake-up latency and period jitter of PeriodicLoop on SteadyClock (clock_nanosleep TIMER_ABSTIME)
// at 100 Hz and 1 kHz. Each benchmark run is one loop of a fixed number of ticks; the figures are
// reported as counters in µs: wake-up latency p50/p99/max, period jitter |period − nominal|
// p50/p99/max, overruns. SCHED_FIFO and mlockall are attempted (best effort; counters say
// whether they took effect). Run on an idle machine; a shared CI box gives pessimistic figures.
#include <benchmark/benchmark.h>
#include <chrono>
#include <cstdint>
#include <cstdio>

#include "softshape/core/clock.hpp"
#include "softshape/rt/periodic_loop.hpp"
#include "softshape/rt/realtime_setup.hpp"
#include "softshape/rt/timing_stats.hpp"

namespace {

using softshape::SteadyClock;
using softshape::rt::DurationSeries;
using softshape::rt::LoopConfig;
using softshape::rt::PeriodicLoop;

double us(std::chrono::nanoseconds d) {
  return static_cast<double>(d.count()) / 1000.0;
}

void loopJitter(benchmark::State& state) {
  const auto hz = state.range(0);
  const auto ticks = static_cast<std::uint64_t>(state.range(1));
  const bool fifo = softshape::rt::configureSchedFifo(80).ok;
  const bool locked = softshape::rt::lockMemory().ok;
  (void)softshape::rt::prefaultStack();

  SteadyClock clock;
  LoopConfig config;
  config.period = std::chrono::nanoseconds(1'000'000'000 / hz);
  config.max_ticks = ticks;
  config.stats_capacity = static_cast<std::size_t>(ticks);
  DurationSeries jitter(static_cast<std::size_t>(ticks));
  std::uint64_t overruns = 0;
  for (auto _ : state) {
    PeriodicLoop loop(clock, config);
    softshape::Clock::TimePoint previous{};
    const auto result = loop.run([&](const softshape::rt::TickInfo& info) noexcept {
      if (info.index > 0) {
        const auto dev = (info.wake_time - previous) - info.period;
        jitter.add(dev < dev.zero() ? -dev : dev);
      }
      previous = info.wake_time;
      return true;
    });
    overruns += result.overruns;
    const auto& lat = loop.stats().wakeLatency();
    state.counters["lat_p50_us"] = us(lat.percentile(50.0));
    state.counters["lat_p99_us"] = us(lat.percentile(99.0));
    state.counters["lat_max_us"] = us(lat.max());
    state.counters["jit_p50_us"] = us(jitter.percentile(50.0));
    state.counters["jit_p99_us"] = us(jitter.percentile(99.0));
    state.counters["jit_max_us"] = us(jitter.max());
    std::fprintf(
        stderr, "%lld Hz: %s\n", static_cast<long long>(hz), loop.stats().summary().c_str());
  }
  state.counters["overruns"] = static_cast<double>(overruns);
  state.counters["sched_fifo"] = fifo ? 1.0 : 0.0;
  state.counters["mlockall"] = locked ? 1.0 : 0.0;
  if (locked) (void)softshape::rt::unlockMemory();
}

BENCHMARK(loopJitter)
    ->Args({100, 500})    // 5 s at 100 Hz
    ->Args({1000, 5000})  // 5 s at 1 kHz
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
