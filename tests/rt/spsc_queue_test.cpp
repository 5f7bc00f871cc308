#include "softshape/rt/spsc_queue.hpp"

#include <cstdint>
#include <deque>
#include <gtest/gtest.h>
#include <random>
#include <thread>

#include "softshape_testing.hpp"

namespace softshape::rt {
namespace {

TEST(SpscQueue, EverySlotIsUsableAndAFullPushIsCountedAsADrop) {
  SpscQueue<int, 8> q;
  EXPECT_EQ(q.capacity(), 8U);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(q.tryPush(i)) << i;
  EXPECT_EQ(q.sizeApprox(), 8U);
  EXPECT_FALSE(q.tryPush(99));
  EXPECT_FALSE(q.tryPush(100));
  EXPECT_EQ(q.dropCount(), 2U);
  EXPECT_EQ(q.pushCount(), 8U);
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(q.tryPop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.tryPop(v));
  EXPECT_TRUE(q.emptyApprox());
  // After draining, the slots are usable again.
  EXPECT_TRUE(q.tryPush(7));
  ASSERT_TRUE(q.tryPop(v));
  EXPECT_EQ(v, 7);
}

TEST(SpscQueue, MatchesAFifoModelOverManyWrapArounds) {
  SpscQueue<std::uint64_t, 16> q;
  std::deque<std::uint64_t> model;
  std::mt19937_64 rng(42);
  std::bernoulli_distribution push(0.55);
  std::uint64_t next = 0;
  std::uint64_t drops = 0;
  for (int step = 0; step < 20000; ++step) {
    if (push(rng)) {
      const bool ok = q.tryPush(next);
      EXPECT_EQ(ok, model.size() < 16U);
      if (ok) {
        model.push_back(next);
      } else {
        ++drops;
      }
      ++next;
    } else {
      std::uint64_t v = 0;
      const bool ok = q.tryPop(v);
      ASSERT_EQ(ok, !model.empty());
      if (ok) {
        EXPECT_EQ(v, model.front());
        model.pop_front();
      }
    }
    ASSERT_EQ(q.sizeApprox(), model.size());
  }
  EXPECT_EQ(q.dropCount(), drops);
  EXPECT_GT(drops, 0U);
}

TEST(SpscQueue, TransfersEveryElementInOrderBetweenTwoThreads) {
  constexpr std::uint64_t kCount = 200000;
  SpscQueue<std::uint64_t, 64> q;  // small, so that both the full and the empty paths are taken
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount; ++i) {
      while (!q.tryPush(i)) {
        ++refused;
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 0;
  bool in_order = true;
  while (expected < kCount) {
    std::uint64_t v = 0;
    if (q.tryPop(v)) {
      in_order = in_order && v == expected;
      ++expected;
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(q.pushCount(), kCount);
  EXPECT_EQ(q.dropCount(), refused);
  std::uint64_t v = 0;
  EXPECT_FALSE(q.tryPop(v));
}

struct Sample {
  double t{0};
  double values[8]{};
};

TEST(SpscQueue, PushAndPopNeverAllocate) {
  SpscQueue<Sample, 32> q;
  Sample s;
  Sample out;
  testing::AllocationCounter allocations;
  for (int round = 0; round < 100; ++round) {
    for (int i = 0; i < 40; ++i) {
      s.t = i;
      (void)q.tryPush(s);
    }
    while (q.tryPop(out)) {
    }
  }
  EXPECT_EQ(allocations.count(), 0U);
  EXPECT_EQ(q.dropCount(), 100U * 8U);
}

TEST(SpscQueue, IndicesLiveOnSeparateCacheLines) {
  EXPECT_GE(alignof(SpscQueue<int, 4>), kCacheLineBytes);
  EXPECT_GE(sizeof(SpscQueue<int, 4>), 3 * kCacheLineBytes);
}

}  // namespace
}  // namespace softshape::rt
