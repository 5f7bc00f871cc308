#include "softshape/rt/timing_stats.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "softshape/core/assert.hpp"
#include "softshape/core/expected.hpp"

namespace softshape::rt {

DurationSeries::DurationSeries(std::size_t capacity) {
  if (capacity == 0) throw SetupError("DurationSeries: capacity must be >= 1, got 0");
  ring_.assign(capacity, 0);
  scratch_.assign(capacity, 0);
}

void DurationSeries::add(Duration sample) noexcept {
  ring_[next_] = sample.count();
  next_ = next_ + 1 == ring_.size() ? 0 : next_ + 1;
  if (count_ == 0) {
    min_ = sample;
    max_ = sample;
  } else {
    min_ = std::min(min_, sample);
    max_ = std::max(max_, sample);
  }
  last_ = sample;
  sum_ns_ += static_cast<long double>(sample.count());
  ++count_;
}

void DurationSeries::reset() noexcept {
  next_ = 0;
  count_ = 0;
  min_ = max_ = last_ = Duration{0};
  sum_ns_ = 0;
}

std::size_t DurationSeries::windowSize() const noexcept {
  return count_ < ring_.size() ? static_cast<std::size_t>(count_) : ring_.size();
}

double DurationSeries::meanNs() const noexcept {
  return count_ == 0 ? 0.0 : static_cast<double>(sum_ns_ / static_cast<long double>(count_));
}

DurationSeries::Duration DurationSeries::percentile(double p) const noexcept {
  const std::size_t n = windowSize();
  if (n == 0) return Duration{0};
  const double clamped = std::isnan(p) ? 100.0 : std::clamp(p, 0.0, 100.0);
  // Nearest rank: rank = ceil(p/100 * n) in 1..n.
  // The relative tolerance keeps e.g. 99.9 % of 1000 at rank 999 despite 99.9 / 100 * 1000 being
  // 999.0000000000001 in binary floating point.
  const double exact_rank = clamped / 100.0 * static_cast<double>(n);
  auto rank = static_cast<std::size_t>(std::ceil(exact_rank * (1.0 - 1e-12)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  // The window holds the first n ring slots until the ring wraps, then all of them.
  std::copy_n(ring_.begin(), n, scratch_.begin());
  const auto kth = scratch_.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(scratch_.begin(), kth, scratch_.begin() + static_cast<std::ptrdiff_t>(n));
  return Duration{*kth};
}

TimingStats::TimingStats(Duration nominal_period, std::size_t capacity)
    : nominal_period_(nominal_period),
      wake_latency_(capacity),
      period_(capacity),
      execution_(capacity),
      io_(capacity) {}

void TimingStats::reset() noexcept {
  wake_latency_.reset();
  period_.reset();
  execution_.reset();
  io_.reset();
  overruns_ = 0;
  missed_periods_ = 0;
}

namespace {

long long toUs(Clock::Duration d) {
  // Rounded to the nearest µs, like cyclictest's integer columns.
  const auto ns = d.count();
  return static_cast<long long>(ns >= 0 ? (ns + 500) / 1000 : -((-ns + 500) / 1000));
}

void appendSeries(std::string& out, const char* name, const DurationSeries& s, bool with_act) {
  char buf[200];
  if (with_act) {
    std::snprintf(buf,
                  sizeof buf,
                  "%s Min:%lld Act:%lld Avg:%lld P50:%lld P99:%lld P99.9:%lld Max:%lld",
                  name,
                  toUs(s.min()),
                  toUs(s.last()),
                  std::llround(s.meanNs() / 1000.0),
                  toUs(s.percentile(50.0)),
                  toUs(s.percentile(99.0)),
                  toUs(s.percentile(99.9)),
                  toUs(s.max()));
  } else {
    std::snprintf(buf,
                  sizeof buf,
                  "%s Min:%lld Avg:%lld P99:%lld Max:%lld",
                  name,
                  toUs(s.min()),
                  std::llround(s.meanNs() / 1000.0),
                  toUs(s.percentile(99.0)),
                  toUs(s.max()));
  }
  out += buf;
}

}  // namespace

std::string TimingStats::summary() const {
  std::string out;
  char head[80];
  std::snprintf(
      head, sizeof head, "I:%lld C:%" PRIu64 " ", toUs(nominal_period_), wake_latency_.count());
  out += head;
  appendSeries(out, "Lat", wake_latency_, true);
  out += " | ";
  appendSeries(out, "Per", period_, false);
  out += " | ";
  appendSeries(out, "Exec", execution_, false);
  out += " | ";
  appendSeries(out, "IO", io_, false);
  char tail[80];
  std::snprintf(
      tail, sizeof tail, " | Overruns:%" PRIu64 " Missed:%" PRIu64, overruns_, missed_periods_);
  out += tail;
  return out;
}

}  // namespace softshape::rt
