// SpscQueue throughput: push+pop on one thread (the cost of the hand-off itself) and a producer
// thread feeding a consumer thread (cross-core traffic), for a log-record-sized element.
#include <atomic>
#include <benchmark/benchmark.h>
#include <cstdint>
#include <thread>

#include "softshape/rt/spsc_queue.hpp"

namespace {

using softshape::rt::SpscQueue;

/// About the size of one control-tick log record (t, q, q̇, τ, currents, ...).
struct Record {
  double values[32]{};
};

template <class T>
void pushPopSameThread(benchmark::State& state) {
  static SpscQueue<T, 1024> queue;
  T in{};
  T out{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(queue.tryPush(in));
    benchmark::DoNotOptimize(queue.tryPop(out));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(sizeof(T)));
}
BENCHMARK_TEMPLATE(pushPopSameThread, std::uint64_t);
BENCHMARK_TEMPLATE(pushPopSameThread, Record);

template <class T>
void producerConsumer(benchmark::State& state) {
  SpscQueue<T, 4096> queue;
  std::atomic<bool> done{false};
  std::uint64_t popped = 0;
  std::thread consumer([&] {
    T out{};
    for (;;) {
      if (queue.tryPop(out)) {
        ++popped;
      } else if (done.load(std::memory_order_acquire)) {
        while (queue.tryPop(out)) ++popped;
        break;
      }
    }
  });
  T in{};
  std::uint64_t pushed = 0;
  for (auto _ : state) {
    while (!queue.tryPush(in)) {
    }
    ++pushed;
  }
  done.store(true, std::memory_order_release);
  consumer.join();
  state.SetItemsProcessed(static_cast<std::int64_t>(pushed));
  state.counters["refused_pushes"] = static_cast<double>(queue.dropCount());
  state.counters["lost"] = static_cast<double>(pushed - popped);
}
BENCHMARK_TEMPLATE(producerConsumer, std::uint64_t)->UseRealTime();
BENCHMARK_TEMPLATE(producerConsumer, Record)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
