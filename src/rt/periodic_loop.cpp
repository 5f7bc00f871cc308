#include "softshape/rt/periodic_loop.hpp"

#include <optional>
#include <string>

#include "softshape/core/expected.hpp"

namespace softshape::rt {

namespace {

// Written by the signal handler; lock-free so the handler is async-signal-safe.
std::atomic<int> g_pending_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void softshapeStopSignalHandler(int signo) {
  g_pending_signal.store(signo, std::memory_order_relaxed);
}

std::string describePeriod(Clock::Duration p) {
  return std::to_string(p.count()) + " ns";
}

}  // namespace

const char* toString(StopReason reason) noexcept {
  switch (reason) {
    case StopReason::kTickRequestedStop:
      return "tick";
    case StopReason::kStopRequested:
      return "stop request";
    case StopReason::kSignal:
      return "signal";
    case StopReason::kTickLimit:
      return "tick limit";
  }
  return "unknown";
}

ScopedStopSignals::ScopedStopSignals() noexcept {
  g_pending_signal.store(0, std::memory_order_relaxed);
  struct sigaction action {};
  action.sa_handler = &softshapeStopSignalHandler;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART needed: the loop polls the flag every tick
  installed_int_ = sigaction(SIGINT, &action, &old_int_) == 0;
  installed_term_ = sigaction(SIGTERM, &action, &old_term_) == 0;
}

ScopedStopSignals::~ScopedStopSignals() {
  if (installed_term_) sigaction(SIGTERM, &old_term_, nullptr);
  if (installed_int_) sigaction(SIGINT, &old_int_, nullptr);
}

int ScopedStopSignals::pendingSignal() noexcept {
  return g_pending_signal.load(std::memory_order_relaxed);
}

PeriodicLoop::PeriodicLoop(Clock& clock, const LoopConfig& config)
    : clock_(clock),
      config_(config),
      stats_(config.period, config.stats_capacity == 0 ? 1 : config.stats_capacity) {
  if (config.period < kMinPeriod || config.period > kMaxPeriod) {
    throw SetupError("PeriodicLoop: LoopConfig.period = " + describePeriod(config.period) +
                     " is outside [" + describePeriod(kMinPeriod) + ", " +
                     describePeriod(kMaxPeriod) + "] (100 Hz to 1 kHz intended)");
  }
  if (config.stats_capacity == 0) {
    throw SetupError("PeriodicLoop: LoopConfig.stats_capacity must be >= 1, got 0");
  }
}

LoopResult PeriodicLoop::runImpl(TickFn fn, void* ctx) noexcept {
  std::optional<ScopedStopSignals> signals;  // no allocation
  if (config_.handle_signals) signals.emplace();

  const Clock::Duration period = config_.period;
  LoopResult result;
  const auto stopCondition = [&]() noexcept {
    if (stop_requested_.load(std::memory_order_acquire)) {
      result.reason = StopReason::kStopRequested;
      return true;
    }
    if (config_.handle_signals) {
      const int signo = ScopedStopSignals::pendingSignal();
      if (signo != 0) {
        result.reason = StopReason::kSignal;
        result.signal = signo;
        return true;
      }
    }
    return false;
  };

  TickInfo info;
  info.period = period;
  Clock::TimePoint deadline = clock_.now() + period;
  Clock::TimePoint previous_wake{};
  std::uint64_t missed_before = 0;
  for (;;) {
    if (stopCondition()) break;
    clock_.sleepUntil(deadline);
    const Clock::TimePoint wake = clock_.now();
    if (stopCondition()) break;

    info.index = result.ticks;
    info.deadline = deadline;
    info.wake_time = wake;
    info.wake_latency = wake - deadline;
    info.missed_periods = missed_before;
    stats_.recordWakeLatency(info.wake_latency);
    if (result.ticks > 0) stats_.recordPeriod(wake - previous_wake);
    previous_wake = wake;

    const bool keep_going = fn(ctx, info);
    const Clock::TimePoint end = clock_.now();
    stats_.recordExecution(end - wake);
    ++result.ticks;
    if (!keep_going) {
      result.reason = StopReason::kTickRequestedStop;
      break;
    }
    if (config_.max_ticks != 0 && result.ticks >= config_.max_ticks) {
      result.reason = StopReason::kTickLimit;
      break;
    }

    deadline += period;
    missed_before = 0;
    if (end > deadline) {
      // First deadline at or after `end`: skip m whole periods, no burst of catch-up ticks.
      const auto behind = (end - deadline).count();
      const auto m = static_cast<std::uint64_t>((behind + period.count() - 1) / period.count());
      deadline += period * static_cast<Clock::Duration::rep>(m);
      missed_before = m;
      ++result.overruns;
      result.missed_periods += m;
      stats_.recordOverrun(m);
    }
  }
  stop_requested_.store(false, std::memory_order_release);
  return result;
}

}  // namespace softshape::rt
