#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <time.h>

#include "softshape/core/assert.hpp"
#include "softshape/core/clock.hpp"

namespace softshape {
namespace detail {
void abortWithMessage(const char* condition, const char* file, int line) noexcept {
  std::fprintf(stderr, "softshape: invariant violated: %s (%s:%d)\n", condition, file, line);
  std::abort();
}
}  // namespace detail

Clock::TimePoint SteadyClock::now() const noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return TimePoint(Duration(static_cast<Duration::rep>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec));
}

void SteadyClock::sleepUntil(TimePoint deadline) noexcept {
  const auto ns = deadline.time_since_epoch().count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

Clock& steadyClock() noexcept {
  static SteadyClock clock;
  return clock;
}

void FakeClock::sleepUntil(TimePoint deadline) noexcept {
  auto current = ns_.load();
  const auto target = deadline.time_since_epoch().count();
  while (current < target && !ns_.compare_exchange_weak(current, target)) {
  }
}
}  // namespace softshape
