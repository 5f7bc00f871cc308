#include "softshape/rt/periodic_loop.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <gtest/gtest.h>
#include <random>
#include <signal.h>
#include <vector>

#include "softshape/core/expected.hpp"

#include "softshape_testing.hpp"

namespace softshape::rt {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;
using TimePoint = Clock::TimePoint;

constexpr Clock::Duration kPeriod = milliseconds(10);

LoopConfig configWith(std::uint64_t max_ticks, Clock::Duration period = kPeriod) {
  LoopConfig c;
  c.period = period;
  c.max_ticks = max_ticks;
  c.handle_signals = false;
  c.stats_capacity = 1024;
  return c;
}

/// A fake clock whose sleepUntil() wakes a fixed time after the deadline (scheduling latency).
class LateClock final : public Clock {
 public:
  explicit LateClock(Duration lateness) : lateness_(lateness) {}
  [[nodiscard]] TimePoint now() const noexcept override { return TimePoint(Duration(ns_.load())); }
  void sleepUntil(TimePoint deadline) noexcept override {
    const auto target = (deadline + lateness_).time_since_epoch().count();
    if (target > ns_.load()) ns_.store(target);
  }
  void advance(Duration d) noexcept { ns_.fetch_add(d.count()); }

 private:
  Duration lateness_;
  std::atomic<Duration::rep> ns_{0};
};

TEST(PeriodicLoop, TicksRunOnAbsoluteDeadlinesOnePeriodApart) {
  FakeClock clock;
  const TimePoint t0 = TimePoint(std::chrono::seconds(3));
  clock.set(t0);
  PeriodicLoop loop(clock, configWith(5));
  std::vector<TickInfo> seen;
  seen.reserve(8);
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    seen.push_back(info);
    return true;
  });
  EXPECT_EQ(r.reason, StopReason::kTickLimit);
  EXPECT_EQ(r.ticks, 5U);
  EXPECT_EQ(r.overruns, 0U);
  ASSERT_EQ(seen.size(), 5U);
  for (std::size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].index, k);
    EXPECT_EQ(seen[k].deadline, t0 + kPeriod * static_cast<int>(k + 1));
    EXPECT_EQ(seen[k].wake_time, seen[k].deadline);
    EXPECT_EQ(seen[k].wake_latency, nanoseconds(0));
    EXPECT_EQ(seen[k].period, kPeriod);
    EXPECT_EQ(seen[k].missed_periods, 0U);
  }
  EXPECT_EQ(loop.stats().tickCount(), 5U);
  EXPECT_EQ(loop.stats().period().count(), 4U);
  EXPECT_EQ(loop.stats().period().min(), kPeriod);
  EXPECT_EQ(loop.stats().period().max(), kPeriod);
}

TEST(PeriodicLoop, ATickOfOneAndAHalfPeriodsSkipsOneWholePeriodEachTime) {
  FakeClock clock;
  PeriodicLoop loop(clock, configWith(4));
  std::vector<TickInfo> seen;
  seen.reserve(8);
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    seen.push_back(info);
    clock.advance(kPeriod * 3 / 2);
    return true;
  });
  ASSERT_EQ(seen.size(), 4U);
  // Deadlines P, 3P, 5P, 7P: one period skipped after each tick, no catch-up burst.
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(seen[k].deadline.time_since_epoch(), kPeriod * static_cast<int>(2 * k + 1)) << k;
    EXPECT_EQ(seen[k].missed_periods, k == 0 ? 0U : 1U);
  }
  EXPECT_EQ(r.overruns, 3U);  // the last tick ends the run before a next deadline exists
  EXPECT_EQ(r.missed_periods, 3U);
  EXPECT_EQ(loop.stats().overrunCount(), 3U);
  EXPECT_EQ(loop.stats().missedPeriods(), 3U);
  EXPECT_EQ(loop.stats().period().min(), 2 * kPeriod);
  EXPECT_EQ(loop.stats().execution().max(), kPeriod * 3 / 2);
}

TEST(PeriodicLoop, ATickOfExactlyOnePeriodIsNotAnOverrun) {
  FakeClock clock;
  PeriodicLoop loop(clock, configWith(6));
  std::vector<TimePoint> deadlines;
  deadlines.reserve(8);
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    deadlines.push_back(info.deadline);
    clock.advance(kPeriod);
    return true;
  });
  EXPECT_EQ(r.overruns, 0U);
  ASSERT_EQ(deadlines.size(), 6U);
  for (std::size_t k = 1; k < deadlines.size(); ++k)
    EXPECT_EQ(deadlines[k] - deadlines[k - 1], kPeriod);
}

TEST(PeriodicLoop, OverrunSchedulingMatchesAGridModelForRandomExecutionTimes) {
  // Model: deadlines lie on the grid t0 + n·P; after a tick on grid index n that ends at e, the
  // next tick runs on index max(n + 1, ceil((e − t0) / P)), having missed (index − n − 1) periods.
  FakeClock clock;
  const TimePoint t0 = TimePoint(milliseconds(1234));
  clock.set(t0);
  PeriodicLoop loop(clock, configWith(2000));
  std::mt19937_64 rng(2024);
  std::uniform_int_distribution<int> pick(0, 9);
  std::uniform_int_distribution<std::int64_t> frac(0, kPeriod.count() * 4);
  std::vector<Clock::Duration> exec(2000);
  for (auto& e : exec) {
    const int kind = pick(rng);
    // Mostly short ticks, some exact multiples of the period, some long random ones.
    e = kind < 6 ? nanoseconds(frac(rng) / 8)
                 : (kind < 8 ? kPeriod * (kind - 5) : nanoseconds(frac(rng)));
  }
  std::vector<TickInfo> seen;
  seen.reserve(exec.size());
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    seen.push_back(info);
    clock.advance(exec[info.index]);
    return true;
  });
  ASSERT_EQ(seen.size(), exec.size());
  std::int64_t n = 1;
  std::uint64_t missed_total = 0;
  std::uint64_t overruns = 0;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    ASSERT_EQ(seen[k].deadline, t0 + kPeriod * n) << "tick " << k;
    const auto end = (seen[k].wake_time + exec[k] - t0).count();
    const std::int64_t ceil_index = (end + kPeriod.count() - 1) / kPeriod.count();
    const std::int64_t next = std::max(n + 1, ceil_index);
    if (k + 1 < seen.size()) {
      const auto missed = static_cast<std::uint64_t>(next - n - 1);
      ASSERT_EQ(seen[k + 1].missed_periods, missed) << "tick " << k + 1;
      missed_total += missed;
      overruns += missed > 0 ? 1U : 0U;
    }
    n = next;
  }
  EXPECT_GT(overruns, 100U);  // the sweep exercises the overrun path
  EXPECT_EQ(r.overruns, overruns);
  EXPECT_EQ(r.missed_periods, missed_total);
}

TEST(PeriodicLoop, WakeLatencyIsNowMinusDeadline) {
  LateClock clock(microseconds(300));
  PeriodicLoop loop(clock, configWith(10));
  const LoopResult r = loop.run(
      [&](const TickInfo& info) noexcept { return info.wake_latency == microseconds(300); });
  EXPECT_EQ(r.reason, StopReason::kTickLimit);
  EXPECT_EQ(loop.stats().wakeLatency().min(), microseconds(300));
  EXPECT_EQ(loop.stats().wakeLatency().max(), microseconds(300));
  EXPECT_EQ(loop.stats().period().percentile(50.0), kPeriod);
  EXPECT_EQ(r.overruns, 0U);
}

TEST(PeriodicLoop, OversleepingBeyondAPeriodCountsAsOverrun) {
  LateClock clock(milliseconds(12));  // wakes 1.2 periods late
  PeriodicLoop loop(clock, configWith(5));
  std::vector<TimePoint> deadlines;
  deadlines.reserve(8);
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    deadlines.push_back(info.deadline);
    return true;
  });
  EXPECT_EQ(r.overruns, 4U);
  EXPECT_EQ(r.missed_periods, 4U);
  ASSERT_EQ(deadlines.size(), 5U);
  // Wake at d + 12 ms: d + P is already past, the next deadline is d + 2P.
  for (std::size_t k = 1; k < deadlines.size(); ++k)
    EXPECT_EQ(deadlines[k] - deadlines[k - 1], 2 * kPeriod);
}

TEST(PeriodicLoop, ExecutionAndIoTimesAreRecordedPerTick) {
  FakeClock clock;
  PeriodicLoop loop(clock, configWith(8));
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    clock.advance(microseconds(1500));
    loop.reportIoTime(microseconds(1000 + 10 * static_cast<int>(info.index)));
    clock.advance(microseconds(500));
    return true;
  });
  EXPECT_EQ(r.ticks, 8U);
  EXPECT_EQ(loop.stats().execution().count(), 8U);
  EXPECT_EQ(loop.stats().execution().min(), microseconds(2000));
  EXPECT_EQ(loop.stats().execution().max(), microseconds(2000));
  EXPECT_EQ(loop.stats().io().count(), 8U);
  EXPECT_EQ(loop.stats().io().min(), microseconds(1000));
  EXPECT_EQ(loop.stats().io().max(), microseconds(1070));
}

TEST(PeriodicLoop, StopsWhenTheTickReturnsFalse) {
  FakeClock clock;
  PeriodicLoop loop(clock, configWith(0));
  std::uint64_t last_index = 0;
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    last_index = info.index;
    return info.index < 3;
  });
  EXPECT_EQ(r.reason, StopReason::kTickRequestedStop);
  EXPECT_EQ(r.ticks, 4U);
  EXPECT_EQ(last_index, 3U);
  EXPECT_STREQ(toString(r.reason), "tick");
}

TEST(PeriodicLoop, StopsOnAStopRequestAndCanRunAgain) {
  FakeClock clock;
  PeriodicLoop loop(clock, configWith(0));
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    if (info.index == 2) loop.requestStop();
    return true;
  });
  EXPECT_EQ(r.reason, StopReason::kStopRequested);
  EXPECT_EQ(r.ticks, 3U);
  // The request was consumed: a second run ticks again.
  LoopConfig c = configWith(2);
  PeriodicLoop again(clock, c);
  again.requestStop();
  const LoopResult none = again.run([](const TickInfo&) noexcept { return true; });
  EXPECT_EQ(none.reason, StopReason::kStopRequested);
  EXPECT_EQ(none.ticks, 0U);
  const LoopResult two = again.run([](const TickInfo&) noexcept { return true; });
  EXPECT_EQ(two.reason, StopReason::kTickLimit);
  EXPECT_EQ(two.ticks, 2U);
}

std::atomic<int> g_custom_handler_calls{0};
extern "C" void customHandler(int) {
  g_custom_handler_calls.fetch_add(1);
}

TEST(PeriodicLoop, SigtermAndSigintStopTheLoopAndThePreviousHandlersAreRestored) {
  g_custom_handler_calls.store(0);
  struct sigaction custom {};
  custom.sa_handler = &customHandler;
  sigemptyset(&custom.sa_mask);
  struct sigaction old_int {};
  struct sigaction old_term {};
  ASSERT_EQ(sigaction(SIGINT, &custom, &old_int), 0);
  ASSERT_EQ(sigaction(SIGTERM, &custom, &old_term), 0);

  for (const int signo : {SIGTERM, SIGINT}) {
    FakeClock clock;
    LoopConfig c = configWith(100);
    c.handle_signals = true;
    PeriodicLoop loop(clock, c);
    const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
      if (info.index == 2) raise(signo);
      return true;
    });
    EXPECT_EQ(r.reason, StopReason::kSignal);
    EXPECT_EQ(r.signal, signo);
    EXPECT_EQ(r.ticks, 3U);
    struct sigaction now {};
    ASSERT_EQ(sigaction(signo, nullptr, &now), 0);
    EXPECT_EQ(now.sa_handler, &customHandler);
  }
  EXPECT_EQ(g_custom_handler_calls.load(), 0);  // the loop's handler took the signals
  raise(SIGINT);
  EXPECT_EQ(g_custom_handler_calls.load(), 1);  // and the custom one is back

  ASSERT_EQ(sigaction(SIGINT, &old_int, nullptr), 0);
  ASSERT_EQ(sigaction(SIGTERM, &old_term, nullptr), 0);
}

TEST(PeriodicLoop, RunDoesNotAllocate) {
  FakeClock clock;
  LoopConfig c = configWith(5000, milliseconds(1));
  c.handle_signals = true;
  PeriodicLoop loop(clock, c);
  std::uint64_t sum = 0;
  testing::AllocationCounter allocations;
  const LoopResult r = loop.run([&](const TickInfo& info) noexcept {
    sum += info.index;
    clock.advance(microseconds(info.index % 7 == 0 ? 1500 : 200));
    return true;
  });
  EXPECT_EQ(allocations.count(), 0U);
  EXPECT_EQ(r.ticks, 5000U);
  EXPECT_GT(r.overruns, 0U);
  EXPECT_EQ(sum, 4999U * 5000U / 2U);
}

TEST(PeriodicLoop, RejectsPeriodsOutsideTheSupportedRange) {
  FakeClock clock;
  EXPECT_THROW(PeriodicLoop(clock, configWith(1, nanoseconds(0))), SetupError);
  EXPECT_THROW(PeriodicLoop(clock, configWith(1, microseconds(10))), SetupError);
  EXPECT_THROW(PeriodicLoop(clock, configWith(1, std::chrono::seconds(11))), SetupError);
  try {
    PeriodicLoop bad(clock, configWith(1, nanoseconds(-5)));
    FAIL() << "negative period accepted";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("LoopConfig.period = -5 ns"), std::string::npos)
        << e.what();
  }
  LoopConfig no_stats = configWith(1);
  no_stats.stats_capacity = 0;
  EXPECT_THROW(PeriodicLoop(clock, no_stats), SetupError);
  EXPECT_NO_THROW(PeriodicLoop(clock, configWith(1, milliseconds(1))));  // 1 kHz
  EXPECT_EQ(LoopConfig{}.period, milliseconds(10));                      // 100 Hz default
}

}  // namespace
}  // namespace softshape::rt
