#pragma once
// An in-memory SerialPort on a FakeClock, for timing tests of the drivers that need no wall time.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "softshape/core/clock.hpp"
#include "softshape/hw/serial/serial_port.hpp"

namespace softshape::hw::fakes {

/// Bytes are scheduled to arrive at points of a FakeClock. read() hands out what has arrived; with
/// nothing there it advances the clock to the next arrival within the timeout (and returns it), or
/// to the end of the timeout (kTimeout). flushInput() drops what has arrived. Every write is
/// recorded with its time and handed to `on_write`, which schedules replies with deliver().
class FakeClockPort final : public SerialPort {
 public:
  using Bytes = std::vector<std::uint8_t>;
  struct Written {
    Clock::TimePoint at;
    Bytes bytes;
  };

  FakeClockPort(FakeClock& clock, std::uint32_t baud) : clock_(clock), baud_(baud) {}

  std::function<void(const Bytes& request)> on_write;
  std::vector<Written> written;
  int flushes{0};
  std::size_t flushed_bytes{0};

  /// `bytes` arrive `after` the current fake time.
  void deliver(Clock::Duration after, Bytes bytes) {
    const Clock::TimePoint at = clock_.now() + after;
    auto it = std::upper_bound(
        pending_.begin(), pending_.end(), at, [](auto t, const Arrival& a) { return t < a.at; });
    pending_.insert(it, Arrival{at, std::move(bytes), 0});
  }
  /// Arrivals not yet read or flushed (future ones included).
  [[nodiscard]] std::size_t pendingArrivals() const noexcept { return pending_.size(); }

  IoStatus write(std::span<const std::uint8_t> bytes) noexcept override {
    written.push_back(Written{clock_.now(), Bytes(bytes.begin(), bytes.end())});
    if (on_write) on_write(written.back().bytes);
    return IoStatus::kOk;
  }

  IoStatus read(std::span<std::uint8_t> buffer,
                std::chrono::nanoseconds timeout,
                std::size_t& n) noexcept override {
    n = 0;
    if (buffer.empty()) return IoStatus::kOk;
    const Clock::TimePoint end = clock_.now() + timeout;
    if (pending_.empty() || pending_.front().at > end) {
      clock_.sleepUntil(end);
      return IoStatus::kTimeout;
    }
    clock_.sleepUntil(pending_.front().at);  // no-op when it has already arrived
    // Hand out everything that has arrived by now, in order.
    while (n < buffer.size() && !pending_.empty() && pending_.front().at <= clock_.now()) {
      Arrival& a = pending_.front();
      const std::size_t k = std::min(buffer.size() - n, a.bytes.size() - a.used);
      std::copy_n(a.bytes.begin() + static_cast<std::ptrdiff_t>(a.used),
                  k,
                  buffer.begin() + static_cast<std::ptrdiff_t>(n));
      n += k;
      a.used += k;
      if (a.used == a.bytes.size()) pending_.erase(pending_.begin());
    }
    return IoStatus::kOk;
  }

  void flushInput() noexcept override {
    ++flushes;
    while (!pending_.empty() && pending_.front().at <= clock_.now()) {
      flushed_bytes += pending_.front().bytes.size() - pending_.front().used;
      pending_.erase(pending_.begin());
    }
  }

  [[nodiscard]] std::uint32_t baudRate() const noexcept override { return baud_; }

 private:
  struct Arrival {
    Clock::TimePoint at;
    Bytes bytes;
    std::size_t used;
  };
  FakeClock& clock_;
  std::uint32_t baud_;
  std::vector<Arrival> pending_;
};

}  // namespace softshape::hw::fakes
