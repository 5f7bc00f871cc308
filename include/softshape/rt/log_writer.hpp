#pragma once
// A non-real-time thread that drains an SpscQueue of log records and hands each record to a sink
// (e.g. one CSV line into a std::FILE*). The real-time side only calls push(): wait-free, no
// allocation, never blocks on disk (every rig tick: one log record to the queue, docs/rig.md).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <thread>
#include <utility>

#include "softshape/core/assert.hpp"
#include "softshape/rt/spsc_queue.hpp"

namespace softshape::rt {

/// Counters of a LogWriter (snapshots; exact after stop()).
struct LogWriterCounts {
  std::uint64_t pushed{0};        ///< records accepted by push()
  std::uint64_t written{0};       ///< records the sink accepted
  std::uint64_t write_errors{0};  ///< records the sink reported as failed
  std::uint64_t dropped{0};       ///< records refused by push() because the queue was full
};

/// Drains records of type `Record` from a `Capacity`-slot queue on its own thread.
///
/// Usage: construct with a sink, start(), push() once per tick from the real-time thread, stop()
/// (also done by the destructor) after the loop. stop() drains every queued record, then calls the
/// flush callback. Size `Capacity` for the longest burst the writer may fall behind by (e.g. a
/// disk stall); a push into a full queue is counted in dropped, never blocks.
template <class Record, std::size_t Capacity = 4096>
class LogWriter {
 public:
  /// Writes one record; returns false when writing failed (counted in write_errors). Runs on the
  /// writer thread only, so it may allocate, format and block.
  using Sink = std::function<bool(const Record&)>;
  /// Called on the writer thread after the final drain in stop() (e.g. std::fflush).
  using Flush = std::function<void()>;

  /// `idle_sleep`: how long the writer thread sleeps when it finds the queue empty.
  explicit LogWriter(Sink sink,
                     Flush flush = {},
                     std::chrono::microseconds idle_sleep = std::chrono::microseconds(500))
      : sink_(std::move(sink)), flush_(std::move(flush)), idle_sleep_(idle_sleep) {
    SOFTSHAPE_DEMAND(static_cast<bool>(sink_));
  }
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  LogWriter(LogWriter&&) = delete;
  LogWriter& operator=(LogWriter&&) = delete;
  ~LogWriter() { stop(); }

  /// Starts the writer thread (setup time; may throw std::system_error). Records pushed before
  /// start() wait in the queue. Calling start() twice is a programming error.
  void start() {
    SOFTSHAPE_DEMAND(!thread_.joinable());
    stop_requested_.store(false, std::memory_order_relaxed);
    thread_ = std::thread([this] { run(); });
  }

  /// Real-time side (one producer thread): enqueues a copy of `record`; false when the queue is
  /// full (the record is dropped and counted). Wait-free, noexcept, no allocation.
  [[nodiscard]] bool push(const Record& record) noexcept { return queue_.tryPush(record); }

  /// Stops the writer: drains all queued records through the sink, then flushes. Idempotent.
  /// When never started, drains and flushes on the calling thread.
  void stop() {
    if (thread_.joinable()) {
      stop_requested_.store(true, std::memory_order_release);
      thread_.join();
    } else if (!queue_.emptyApprox()) {
      drainAndFlush();
    }
  }

  /// True while the writer thread runs.
  [[nodiscard]] bool running() const noexcept { return thread_.joinable(); }

  /// Counter snapshot.
  [[nodiscard]] LogWriterCounts counts() const noexcept {
    LogWriterCounts c;
    c.pushed = queue_.pushCount();
    c.written = written_.load(std::memory_order_relaxed);
    c.write_errors = write_errors_.load(std::memory_order_relaxed);
    c.dropped = queue_.dropCount();
    return c;
  }
  /// Records written by the sink so far.
  [[nodiscard]] std::uint64_t written() const noexcept { return counts().written; }
  /// Records dropped because the queue was full.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return queue_.dropCount(); }

  /// Queue capacity in records.
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  void run() {
    for (;;) {
      // Read the flag before draining: a record pushed before stop() was requested is seen by the
      // final drain below.
      const bool stopping = stop_requested_.load(std::memory_order_acquire);
      if (drainOnce() == 0) {
        if (stopping) break;
        std::this_thread::sleep_for(idle_sleep_);
      }
    }
    drainAndFlush();
  }

  std::size_t drainOnce() {
    std::size_t n = 0;
    while (queue_.tryPop(scratch_)) {
      if (sink_(scratch_)) {
        written_.fetch_add(1, std::memory_order_relaxed);
      } else {
        write_errors_.fetch_add(1, std::memory_order_relaxed);
      }
      ++n;
    }
    return n;
  }

  void drainAndFlush() {
    drainOnce();
    if (flush_) flush_();
  }

  SpscQueue<Record, Capacity> queue_;
  Sink sink_;
  Flush flush_;
  std::chrono::microseconds idle_sleep_;
  Record scratch_{};
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> write_errors_{0};
  std::thread thread_;
};

/// A sink that writes each record with `format(file, record)` (which returns false on failure, e.g.
/// when std::fprintf returns a negative value), and a flush that calls std::fflush(file). The file
/// stays owned by the caller and must outlive the LogWriter.
template <class Record, class Format>
[[nodiscard]] std::pair<std::function<bool(const Record&)>, std::function<void()>> makeFileSink(
    std::FILE* file, Format format) {
  SOFTSHAPE_DEMAND(file != nullptr);
  return {[file, format](const Record& r) { return static_cast<bool>(format(file, r)); },
          [file] { std::fflush(file); }};
}

}  // namespace softshape::rt
