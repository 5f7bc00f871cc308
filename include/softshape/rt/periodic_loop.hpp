#pragma once
// The periodic control loop: a tick
// function on absolute deadlines of a monotonic Clock, overruns skipped like ros2_control (whole
// missed periods are counted, never caught up in a burst), stopped by the tick, a stop request or
// SIGINT/SIGTERM.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <signal.h>
#include <type_traits>
#include <utility>

#include "softshape/core/clock.hpp"
#include "softshape/rt/timing_stats.hpp"

namespace softshape::rt {

/// What a tick sees.
struct TickInfo {
  std::uint64_t index{0};           ///< 0 for the first tick
  Clock::TimePoint deadline{};      ///< when this tick was scheduled to wake
  Clock::TimePoint wake_time{};     ///< when it actually woke (Clock::now() after the sleep)
  Clock::Duration wake_latency{0};  ///< wake_time − deadline
  Clock::Duration period{0};        ///< nominal period
  std::uint64_t missed_periods{0};  ///< whole periods skipped just before this tick (overrun)
};

/// Why run() returned.
enum class [[nodiscard]] StopReason{
    kTickRequestedStop,  ///< the tick function returned false
    kStopRequested,      ///< requestStop() was called
    kSignal,             ///< SIGINT or SIGTERM arrived
    kTickLimit,          ///< LoopConfig::max_ticks ticks were run
};

/// A short name for a StopReason ("tick", "stop request", "signal", "tick limit").
[[nodiscard]] const char* toString(StopReason reason) noexcept;

/// Settings of a PeriodicLoop.
struct LoopConfig {
  /// Nominal period; the loop is meant for 100 Hz (default) up to 1 kHz.
  Clock::Duration period{std::chrono::milliseconds(10)};
  /// Stop after this many ticks (0: no limit).
  std::uint64_t max_ticks{0};
  /// Install SIGINT/SIGTERM handlers for the duration of run() (old handlers are restored).
  bool handle_signals{true};
  /// Percentile window of the timing statistics, in samples per series.
  std::size_t stats_capacity{TimingStats::kDefaultCapacity};
};

/// Accepted periods: [kMinPeriod, kMaxPeriod].
inline constexpr Clock::Duration kMinPeriod = std::chrono::microseconds(100);
inline constexpr Clock::Duration kMaxPeriod = std::chrono::seconds(10);

/// What run() reports.
struct LoopResult {
  StopReason reason{StopReason::kStopRequested};
  std::uint64_t ticks{0};           ///< ticks run
  std::uint64_t overruns{0};        ///< ticks that ended past the next deadline
  std::uint64_t missed_periods{0};  ///< whole periods skipped by those overruns
  int signal{0};                    ///< the signal number when reason == kSignal
};

/// Runs a tick function periodically on absolute deadlines d_k of `clock`.
///
/// Schedule: d_0 = now() + period at the start of run(); after tick k ends at time e,
/// d_{k+1} = d_k + period, and when e > d_{k+1} (overrun) the deadline moves on to the first
/// d_k + m·period >= e; the m − 1 skipped periods plus the late one count as `m` missed periods
/// (ros2_control's "missed cycles"), and no catch-up ticks are run.
///
/// Timing per tick: wake latency (now − deadline), actual period (between wake-ups), execution
/// (wake-up to end of tick) and, when the tick reports it via reportIoTime(), I/O time, all into
/// stats(). run() itself neither allocates nor throws; with FakeClock it is fully deterministic.
class PeriodicLoop {
 public:
  /// Throws SetupError when config.period is outside [kMinPeriod, kMaxPeriod] or
  /// config.stats_capacity is 0. `clock` must outlive the loop.
  PeriodicLoop(Clock& clock, const LoopConfig& config);
  PeriodicLoop(const PeriodicLoop&) = delete;
  PeriodicLoop& operator=(const PeriodicLoop&) = delete;
  PeriodicLoop(PeriodicLoop&&) = delete;
  PeriodicLoop& operator=(PeriodicLoop&&) = delete;
  ~PeriodicLoop() = default;

  /// Runs `tick` (callable as `bool(const TickInfo&) noexcept`; return false to stop) until it
  /// stops; see the class comment. Call from the thread that should run the loop (after the
  /// real-time setup helpers). Timing statistics accumulate across runs until stats().reset().
  template <class Tick>
  LoopResult run(Tick&& tick) {
    static_assert(std::is_nothrow_invocable_r_v<bool, Tick&, const TickInfo&>,
                  "the tick must be callable as bool(const TickInfo&) noexcept");
    using Fn = std::remove_reference_t<Tick>;
    return runImpl(
        [](void* ctx, const TickInfo& info) noexcept -> bool {
          return (*static_cast<Fn*>(ctx))(info);
        },
        const_cast<void*>(static_cast<const void*>(&tick)));
  }

  /// Asks the running loop to stop before its next tick (any thread, async-signal-safe). A request
  /// made before run() makes run() return at once; run() clears the request when it returns.
  void requestStop() noexcept { stop_requested_.store(true, std::memory_order_release); }

  /// For the tick function: time spent in device I/O during the current tick.
  void reportIoTime(Clock::Duration io) noexcept { stats_.recordIo(io); }

  [[nodiscard]] const TimingStats& stats() const noexcept { return stats_; }
  [[nodiscard]] TimingStats& stats() noexcept { return stats_; }
  [[nodiscard]] Clock::Duration period() const noexcept { return config_.period; }
  [[nodiscard]] const LoopConfig& config() const noexcept { return config_; }

 private:
  using TickFn = bool (*)(void*, const TickInfo&) noexcept;
  LoopResult runImpl(TickFn fn, void* ctx) noexcept;

  Clock& clock_;
  LoopConfig config_;
  TimingStats stats_;
  std::atomic<bool> stop_requested_{false};
};

/// Installs SIGINT/SIGTERM handlers that only record the signal in an atomic flag, and restores
/// the previous handlers on destruction. Nestable (each guard restores what it replaced).
class ScopedStopSignals {
 public:
  ScopedStopSignals() noexcept;
  ScopedStopSignals(const ScopedStopSignals&) = delete;
  ScopedStopSignals& operator=(const ScopedStopSignals&) = delete;
  ScopedStopSignals(ScopedStopSignals&&) = delete;
  ScopedStopSignals& operator=(ScopedStopSignals&&) = delete;
  ~ScopedStopSignals();

  /// The last SIGINT/SIGTERM received since the innermost guard was installed, 0 if none.
  [[nodiscard]] static int pendingSignal() noexcept;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  bool installed_int_{false};
  bool installed_term_{false};
};

}  // namespace softshape::rt
