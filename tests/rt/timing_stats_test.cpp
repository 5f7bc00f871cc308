#include "softshape/rt/timing_stats.hpp"

#include <algorithm>
#include <chrono>
#include <gtest/gtest.h>
#include <numeric>
#include <random>
#include <vector>

#include "softshape/core/expected.hpp"

#include "softshape_testing.hpp"

namespace softshape::rt {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;

TEST(DurationSeries, NearestRankPercentilesOfAShuffledRange) {
  std::vector<int> values(1000);
  std::iota(values.begin(), values.end(), 1);
  std::mt19937_64 rng(7);
  std::shuffle(values.begin(), values.end(), rng);
  DurationSeries s(1000);
  for (int v : values) s.add(microseconds(v));
  EXPECT_EQ(s.count(), 1000U);
  EXPECT_EQ(s.min(), microseconds(1));
  EXPECT_EQ(s.max(), microseconds(1000));
  EXPECT_DOUBLE_EQ(s.meanNs(), 500.5e3);
  EXPECT_EQ(s.percentile(0.0), microseconds(1));
  EXPECT_EQ(s.percentile(50.0), microseconds(500));
  EXPECT_EQ(s.percentile(99.0), microseconds(990));
  EXPECT_EQ(s.percentile(99.9), microseconds(999));
  EXPECT_EQ(s.percentile(100.0), microseconds(1000));
  EXPECT_EQ(s.last(), microseconds(values.back()));
}

TEST(DurationSeries, PercentilesCoverTheLatestWindowWhileExtremesCoverEverything) {
  DurationSeries s(10);
  for (int v = 1; v <= 25; ++v) s.add(nanoseconds(v));
  EXPECT_EQ(s.count(), 25U);
  EXPECT_EQ(s.windowSize(), 10U);
  EXPECT_EQ(s.min(), nanoseconds(1));  // over all samples
  EXPECT_EQ(s.max(), nanoseconds(25));
  EXPECT_DOUBLE_EQ(s.meanNs(), 13.0);
  EXPECT_EQ(s.percentile(0.0), nanoseconds(16));  // window holds 16..25
  EXPECT_EQ(s.percentile(50.0), nanoseconds(20));
  EXPECT_EQ(s.percentile(100.0), nanoseconds(25));
}

TEST(DurationSeries, EmptyAndResetGiveZeros) {
  DurationSeries s(4);
  EXPECT_EQ(s.percentile(50.0), nanoseconds(0));
  EXPECT_EQ(s.meanNs(), 0.0);
  s.add(nanoseconds(-5));  // negative latencies (early wake-ups) are kept
  EXPECT_EQ(s.min(), nanoseconds(-5));
  s.reset();
  EXPECT_EQ(s.count(), 0U);
  EXPECT_EQ(s.max(), nanoseconds(0));
  EXPECT_EQ(s.windowSize(), 0U);
  EXPECT_THROW(DurationSeries(0), SetupError);
}

TEST(DurationSeries, AddAndPercentileDoNotAllocate) {
  DurationSeries s(256);
  testing::AllocationCounter allocations;
  for (int i = 0; i < 1000; ++i) s.add(nanoseconds(i % 97));
  const auto p99 = s.percentile(99.0);
  EXPECT_EQ(allocations.count(), 0U);
  EXPECT_GT(p99.count(), 0);
}

TEST(TimingStats, SummaryIsACyclictestLikeLine) {
  TimingStats stats(milliseconds(10), 100);
  stats.recordWakeLatency(microseconds(3));
  stats.recordWakeLatency(microseconds(5));
  stats.recordWakeLatency(microseconds(10));
  stats.recordPeriod(microseconds(9998));
  stats.recordPeriod(microseconds(10002));
  stats.recordExecution(microseconds(100));
  stats.recordExecution(microseconds(200));
  stats.recordExecution(microseconds(300));
  for (int i = 0; i < 3; ++i) stats.recordIo(microseconds(50));
  stats.recordOverrun(2);
  EXPECT_EQ(stats.tickCount(), 3U);
  EXPECT_EQ(stats.overrunCount(), 1U);
  EXPECT_EQ(stats.missedPeriods(), 2U);
  EXPECT_EQ(stats.summary(),
            "I:10000 C:3 Lat Min:3 Act:10 Avg:6 P50:5 P99:10 P99.9:10 Max:10 | Per Min:9998 "
            "Avg:10000 P99:10002 Max:10002 | Exec Min:100 Avg:200 P99:300 Max:300 | IO Min:50 "
            "Avg:50 P99:50 Max:50 | Overruns:1 Missed:2");
  stats.reset();
  EXPECT_EQ(stats.tickCount(), 0U);
  EXPECT_EQ(stats.overrunCount(), 0U);
  EXPECT_EQ(stats.missedPeriods(), 0U);
}

}  // namespace
}  // namespace softshape::rt
