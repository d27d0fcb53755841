#pragma once
/// @file A bounded, lock-free single-producer single-consumer queue (after ETL's
/// queue_spsc_atomic) for vision results: a pipeline thread pushes, the 500 Hz cycle pops.
/// Never blocks, never allocates. (firmware/ has the same shape for telemetry, in the other
/// direction; vision cannot include firmware, and control/ holds no threading code.)

#include <array>
#include <atomic>
#include <cstddef>

namespace dualarm::vision {

/// @tparam T default-constructible, copy-assignable, no allocation on copy.
/// @tparam N capacity, a power of two.
template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  /// Producer side. @return false (nothing written) when full.
  /// @note Real-time safe: no allocation, no locks, no throw.
  bool try_push(const T& value) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return false;
    buffer_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. @return false when empty. @note Real-time safe: no allocation, no locks.
  bool try_pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = buffer_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// A snapshot of the number of elements.
  [[nodiscard]] std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  static constexpr std::size_t capacity() noexcept { return N; }

 private:
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::array<T, N> buffer_{};
};

}  // namespace dualarm::vision
