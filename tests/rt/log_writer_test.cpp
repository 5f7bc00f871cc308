#include "softshape/rt/log_writer.hpp"

#include <cstdint>
#include <cstdio>
#include <gtest/gtest.h>
#include <string>
#include <thread>
#include <vector>

#include "softshape_testing.hpp"

namespace softshape::rt {
namespace {

struct Record {
  std::uint64_t tick{0};
  double value{0.0};
};

TEST(LogWriter, EveryRecordFromAProducerThreadArrivesInOrder) {
  constexpr std::uint64_t kCount = 20000;
  std::vector<Record> received;
  received.reserve(kCount);
  int flushes = 0;
  // Sized for the whole burst: nothing can be lost however slow the writer thread is.
  LogWriter<Record, 32768> writer(
      [&](const Record& r) {
        received.push_back(r);
        return true;
      },
      [&] { ++flushes; });
  writer.start();
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount; ++i) {
      EXPECT_TRUE(writer.push(Record{i, 0.5 * static_cast<double>(i)}));
    }
  });
  producer.join();
  writer.stop();
  EXPECT_FALSE(writer.running());
  const LogWriterCounts c = writer.counts();
  EXPECT_EQ(c.pushed, kCount);
  EXPECT_EQ(c.written, kCount);
  EXPECT_EQ(c.dropped, 0U);
  EXPECT_EQ(c.write_errors, 0U);
  ASSERT_EQ(received.size(), kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) {
    ASSERT_EQ(received[i].tick, i);
    ASSERT_EQ(received[i].value, 0.5 * static_cast<double>(i));
  }
  EXPECT_EQ(flushes, 1);
  writer.stop();  // idempotent: no second flush
  EXPECT_EQ(flushes, 1);
}

TEST(LogWriter, ASmallQueueDeliversEverythingWhenTheProducerRetries) {
  constexpr std::uint64_t kCount = 50000;
  std::uint64_t next_expected = 0;
  bool in_order = true;
  LogWriter<Record, 16> writer(
      [&](const Record& r) {
        in_order = in_order && r.tick == next_expected;
        ++next_expected;
        return true;
      },
      {},
      std::chrono::microseconds(0));
  writer.start();
  std::uint64_t refused = 0;
  for (std::uint64_t i = 0; i < kCount; ++i) {
    while (!writer.push(Record{i, 0.0})) {
      ++refused;
      std::this_thread::yield();
    }
  }
  writer.stop();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(writer.written(), kCount);
  EXPECT_EQ(writer.dropped(), refused);  // each refused push is counted
}

TEST(LogWriter, OverflowIsCountedNotSilent) {
  std::vector<std::uint64_t> ticks;
  LogWriter<Record, 8> writer([&](const Record& r) {
    ticks.push_back(r.tick);
    return true;
  });
  // Writer not started: the queue fills up.
  int accepted = 0;
  for (std::uint64_t i = 0; i < 13; ++i) accepted += writer.push(Record{i, 0.0}) ? 1 : 0;
  EXPECT_EQ(accepted, 8);
  EXPECT_EQ(writer.dropped(), 5U);
  writer.start();
  writer.stop();
  const LogWriterCounts c = writer.counts();
  EXPECT_EQ(c.pushed, 8U);
  EXPECT_EQ(c.written, 8U);
  EXPECT_EQ(c.dropped, 5U);
  EXPECT_EQ(c.pushed + c.dropped, 13U);
  EXPECT_EQ(ticks, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7}));
}

TEST(LogWriter, WritesCsvLinesThroughAFileSinkAndFlushesAtStop) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    auto [sink, flush] = makeFileSink<Record>(file, [](std::FILE* f, const Record& r) {
      return std::fprintf(f, "%llu,%.3f\n", static_cast<unsigned long long>(r.tick), r.value) > 0;
    });
    LogWriter<Record, 64> writer(std::move(sink), std::move(flush));
    writer.start();
    for (std::uint64_t i = 0; i < 5; ++i)
      ASSERT_TRUE(writer.push(Record{i, 0.25 * static_cast<double>(i)}));
    writer.stop();
    EXPECT_EQ(writer.written(), 5U);
  }
  std::rewind(file);
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, file) != nullptr) text += buf;
  std::fclose(file);
  EXPECT_EQ(text, "0,0.000\n1,0.250\n2,0.500\n3,0.750\n4,1.000\n");
}

TEST(LogWriter, SinkFailuresAreCountedSeparately) {
  LogWriter<Record, 64> writer([](const Record& r) { return r.tick % 3 != 0; });
  for (std::uint64_t i = 0; i < 30; ++i) ASSERT_TRUE(writer.push(Record{i, 0.0}));
  writer.start();
  writer.stop();
  EXPECT_EQ(writer.counts().written, 20U);
  EXPECT_EQ(writer.counts().write_errors, 10U);
}

TEST(LogWriter, DestructorDrainsAndFlushes) {
  std::vector<std::uint64_t> ticks;
  int flushes = 0;
  {
    LogWriter<Record, 16> writer(
        [&](const Record& r) {
          ticks.push_back(r.tick);
          return true;
        },
        [&] { ++flushes; });
    writer.start();
    for (std::uint64_t i = 0; i < 10; ++i) ASSERT_TRUE(writer.push(Record{i, 0.0}));
  }
  EXPECT_EQ(ticks.size(), 10U);
  EXPECT_EQ(flushes, 1);
}

TEST(LogWriter, PushNeverAllocates) {
  LogWriter<Record, 128> writer([](const Record&) { return true; });
  testing::AllocationCounter allocations;
  for (std::uint64_t i = 0; i < 200; ++i) (void)writer.push(Record{i, 1.0});
  EXPECT_EQ(allocations.count(), 0U);
  EXPECT_EQ(writer.dropped(), 72U);
}

}  // namespace
}  // namespace softshape::rt
