#pragma once
// Lock-free single-producer single-consumer ring buffer: the hand-off from the real-time loop to
// non-real-time consumers (the log writer).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <utility>

namespace softshape::rt {

/// Size of a cache line on the targets we run on (x86-64, aarch64); used to keep the producer's and
/// the consumer's indices on separate lines (no false sharing).
inline constexpr std::size_t kCacheLineBytes = 64;

/// A bounded lock-free FIFO for exactly one producer thread and one consumer thread.
///
/// - `Capacity` slots (a power of two, >= 2), all usable; the storage is allocated once in the
///   constructor, never afterwards.
/// - tryPush()/tryPop() are wait-free, noexcept and never allocate; acquire/release ordering on
///   the two indices publishes each element to the other side.
/// - A push into a full queue fails and increments dropCount() (overflow is counted, not silent).
///
/// T must be default-constructible and nothrow copy/move-assignable (records are plain structs).
template <class T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "SpscQueue capacity must be a power of two >= 2");
  static_assert(std::is_default_constructible_v<T>, "SpscQueue elements are preallocated");
  static_assert(std::is_nothrow_copy_assignable_v<T> && std::is_nothrow_move_assignable_v<T>,
                "SpscQueue element assignment must not throw (tryPush/tryPop are noexcept)");

 public:
  using value_type = T;

  /// Allocates the Capacity slots (the only allocation this object ever makes).
  SpscQueue() : slots_(std::make_unique<T[]>(Capacity)) {}
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;
  SpscQueue(SpscQueue&&) = delete;
  SpscQueue& operator=(SpscQueue&&) = delete;
  ~SpscQueue() = default;

  /// Number of slots.
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

  /// Producer side: copies `value` in; false (and one more drop counted) when the queue is full.
  [[nodiscard]] bool tryPush(const T& value) noexcept {
    return emplaceWith([&](T& slot) { slot = value; });
  }

  /// Producer side: moves `value` in; false (and one more drop counted) when the queue is full.
  [[nodiscard]] bool tryPush(T&& value) noexcept {
    return emplaceWith([&](T& slot) { slot = std::move(value); });
  }

  /// Consumer side: moves the oldest element into `out`; false when the queue is empty.
  [[nodiscard]] bool tryPop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == cached_head_) {
      cached_head_ = head_.load(std::memory_order_acquire);
      if (tail == cached_head_) return false;
    }
    out = std::move(slots_[tail & kMask]);
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Number of stored elements; exact when called from either side while the other is idle,
  /// otherwise a snapshot.
  [[nodiscard]] std::size_t sizeApprox() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return head - tail;
  }

  /// True when no element is stored (a snapshot, see sizeApprox()).
  [[nodiscard]] bool emptyApprox() const noexcept { return sizeApprox() == 0; }

  /// Number of pushes refused because the queue was full (any thread may read it).
  [[nodiscard]] std::uint64_t dropCount() const noexcept {
    return drops_.load(std::memory_order_relaxed);
  }

  /// Number of successful pushes so far.
  [[nodiscard]] std::uint64_t pushCount() const noexcept {
    return static_cast<std::uint64_t>(head_.load(std::memory_order_relaxed));
  }

 private:
  static constexpr std::size_t kMask = Capacity - 1;

  template <class Assign>
  bool emplaceWith(Assign&& assign) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - cached_tail_ == Capacity) {
      cached_tail_ = tail_.load(std::memory_order_acquire);
      if (head - cached_tail_ == Capacity) {
        drops_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    assign(slots_[head & kMask]);
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Indices grow without bound and are masked on access (unsigned wrap-around is well defined and
  // harmless because Capacity divides 2^64).
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};  ///< next slot to write (producer)
  std::size_t cached_tail_{0};                                 ///< producer's view of tail_
  std::atomic<std::uint64_t> drops_{0};                        ///< written by the producer only
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};  ///< next slot to read (consumer)
  std::size_t cached_head_{0};                                 ///< consumer's view of head_
  alignas(kCacheLineBytes) std::unique_ptr<T[]> slots_;
};

}  // namespace softshape::rt
