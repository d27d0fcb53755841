#pragma once
/// @file A fixed-capacity, lock-free single-producer single-consumer ring (after ETL's
/// queue_spsc_atomic), shared by both directions between the cycle and its helper threads: the
/// cycle pushes telemetry for the logger (firmware), a vision pipeline pushes results for the
/// cycle (vision). A data structure, not threading code: it creates no thread, never blocks,
/// never allocates.

#include <array>
#include <atomic>
#include <cstddef>

namespace dualarm::control {

/// @tparam T trivially copyable element. @tparam N capacity, a power of two.
template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  /// Producer side. @return false (and nothing is written) when the ring is full.
  /// @note Real-time safe: no allocation, no locks, no throw.
  bool try_push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= N) return false;
    buffer_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. @return false when empty.
  bool try_pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    out = buffer_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Number of elements (exact from either side when the other is idle; a snapshot otherwise).
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  static constexpr std::size_t capacity() noexcept { return N; }

 private:
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::array<T, N> buffer_{};
};

}  // namespace dualarm::control
