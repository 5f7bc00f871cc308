#include "softshape/core/clock.hpp"

#include <chrono>
#include <gtest/gtest.h>

namespace softshape {
namespace {
using namespace std::chrono_literals;

TEST(FakeClock, OnlyMovesWhenToldAndSleepJumpsToDeadline) {
  FakeClock clock;
  const auto t0 = clock.now();
  EXPECT_EQ(clock.now(), t0);
  clock.advance(5ms);
  EXPECT_EQ(clock.now() - t0, 5ms);
  clock.sleepUntil(t0 + 12ms);
  EXPECT_EQ(clock.now() - t0, 12ms);
  clock.sleepUntil(t0 + 1ms);  // a deadline in the past does not move time backwards
  EXPECT_EQ(clock.now() - t0, 12ms);
}

TEST(SteadyClock, IsMonotonicAndSleepsAtLeastUntilDeadline) {
  SteadyClock clock;
  const auto t0 = clock.now();
  clock.sleepUntil(t0 + 2ms);
  const auto t1 = clock.now();
  EXPECT_GE(t1 - t0, 2ms);
}

}  // namespace
}  // namespace softshape
