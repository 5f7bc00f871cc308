#pragma once
// Timing statistics of the periodic loop: wake-up latency, period,
// execution time and I/O time per tick, overruns and missed periods, and a cyclictest-like summary.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "softshape/core/clock.hpp"

namespace softshape::rt {

/// A stream of duration samples [ns] with running count/min/mean/max over every sample, and a
/// preallocated ring of the latest `capacity` samples for exact percentiles.
///
/// add() is noexcept, O(1) and never allocates. percentile() sorts a preallocated scratch copy
/// (O(n log n), no allocation): call it outside the loop.
class DurationSeries {
 public:
  using Duration = Clock::Duration;

  /// Preallocates `capacity` (>= 1) samples for the percentile window.
  explicit DurationSeries(std::size_t capacity);

  /// Records one sample (negative durations are kept as they are).
  void add(Duration sample) noexcept;

  /// Forgets all samples (keeps the storage).
  void reset() noexcept;

  /// Number of samples ever added.
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// Samples currently held for percentiles: min(count(), capacity()).
  [[nodiscard]] std::size_t windowSize() const noexcept;
  /// Size of the percentile window.
  [[nodiscard]] std::size_t capacity() const noexcept { return ring_.size(); }
  /// Smallest sample (0 when empty).
  [[nodiscard]] Duration min() const noexcept { return count_ == 0 ? Duration{0} : min_; }
  /// Largest sample (0 when empty).
  [[nodiscard]] Duration max() const noexcept { return count_ == 0 ? Duration{0} : max_; }
  /// Arithmetic mean [ns] over all samples (0 when empty).
  [[nodiscard]] double meanNs() const noexcept;
  /// Latest sample (0 when empty).
  [[nodiscard]] Duration last() const noexcept { return last_; }

  /// Nearest-rank percentile over the window: the smallest sample s with at least p % of the
  /// window <= s; p in [0, 100] (p = 0 gives the window minimum). 0 when empty.
  [[nodiscard]] Duration percentile(double p) const noexcept;

 private:
  std::vector<Duration::rep> ring_;
  mutable std::vector<Duration::rep> scratch_;
  std::size_t next_{0};
  std::uint64_t count_{0};
  Duration min_{0};
  Duration max_{0};
  Duration last_{0};
  long double sum_ns_{0};
};

/// Per-tick timing of a periodic loop.
class TimingStats {
 public:
  using Duration = Clock::Duration;

  /// Default percentile window: 2^16 samples per series (11 min at 100 Hz, 65 s at 1 kHz).
  static constexpr std::size_t kDefaultCapacity = std::size_t{1} << 16;

  /// `nominal_period`: the loop's period (shown in the summary); `capacity`: percentile window.
  explicit TimingStats(Duration nominal_period, std::size_t capacity = kDefaultCapacity);

  /// Wake-up latency of one tick: actual wake time − deadline.
  void recordWakeLatency(Duration d) noexcept { wake_latency_.add(d); }
  /// Actual period: this tick's wake time − the previous tick's wake time.
  void recordPeriod(Duration d) noexcept { period_.add(d); }
  /// Execution time of one tick (wake-up to end of the tick function).
  void recordExecution(Duration d) noexcept { execution_.add(d); }
  /// Time spent in device I/O during one tick (reported by the tick function).
  void recordIo(Duration d) noexcept { io_.add(d); }
  /// One overrun that skipped `missed_periods` (>= 1) whole periods.
  void recordOverrun(std::uint64_t missed_periods) noexcept {
    ++overruns_;
    missed_periods_ += missed_periods;
  }
  /// Forgets everything (keeps the storage).
  void reset() noexcept;

  [[nodiscard]] const DurationSeries& wakeLatency() const noexcept { return wake_latency_; }
  [[nodiscard]] const DurationSeries& period() const noexcept { return period_; }
  [[nodiscard]] const DurationSeries& execution() const noexcept { return execution_; }
  [[nodiscard]] const DurationSeries& io() const noexcept { return io_; }
  /// Number of ticks whose end lay beyond the next deadline.
  [[nodiscard]] std::uint64_t overrunCount() const noexcept { return overruns_; }
  /// Total whole periods skipped by overruns (no catch-up ticks were run for them).
  [[nodiscard]] std::uint64_t missedPeriods() const noexcept { return missed_periods_; }
  /// Ticks recorded (= wake-latency samples).
  [[nodiscard]] std::uint64_t tickCount() const noexcept { return wake_latency_.count(); }
  [[nodiscard]] Duration nominalPeriod() const noexcept { return nominal_period_; }

  /// One line in the manner of cyclictest, all times in µs, e.g.
  /// `I:10000 C:2000 Lat Min:3 Act:12 Avg:9 P50:8 P99:40 P99.9:61 Max:75 | Per ... | Exec ...
  /// | IO ... | Overruns:0 Missed:0`. Allocates: call it outside the loop.
  [[nodiscard]] std::string summary() const;

 private:
  Duration nominal_period_;
  DurationSeries wake_latency_;
  DurationSeries period_;
  DurationSeries execution_;
  DurationSeries io_;
  std::uint64_t overruns_{0};
  std::uint64_t missed_periods_{0};
};

}  // namespace softshape::rt
