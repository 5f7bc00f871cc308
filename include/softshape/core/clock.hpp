#pragma once
// Monotonic time behind an interface so tests can run on a fake clock (docs/conventions.md "Time").

#include <atomic>
#include <chrono>

namespace softshape {

/// A monotonic clock. Implementations must be thread-safe.
class Clock {
 public:
  using Duration = std::chrono::nanoseconds;
  using TimePoint = std::chrono::time_point<std::chrono::steady_clock, Duration>;
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  virtual ~Clock() = default;
  [[nodiscard]] virtual TimePoint now() const noexcept = 0;
  /// Blocks until `deadline` (a fake clock advances to it instead).
  virtual void sleepUntil(TimePoint deadline) noexcept = 0;
};

/// std::chrono::steady_clock with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME).
class SteadyClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const noexcept override;
  void sleepUntil(TimePoint deadline) noexcept override;
};

/// A clock that only moves when told to; sleepUntil() jumps to the deadline.
class FakeClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const noexcept override { return TimePoint(Duration(ns_.load())); }
  void sleepUntil(TimePoint deadline) noexcept override;
  void advance(Duration d) noexcept { ns_.fetch_add(d.count()); }
  void set(TimePoint t) noexcept { ns_.store(t.time_since_epoch().count()); }

 private:
  std::atomic<Duration::rep> ns_{0};
};

/// The process-wide SteadyClock: the default clock of every device driver and serial port.
[[nodiscard]] Clock& steadyClock() noexcept;

}  // namespace softshape
