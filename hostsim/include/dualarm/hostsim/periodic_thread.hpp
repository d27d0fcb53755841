#pragma once
/// @file The simulator's own clock for the wire-level simulation: a thread that calls a tick
/// function at a fixed period on absolute CLOCK_MONOTONIC deadlines (like the robot controller's
/// interpolation clock, independent of the controller's), and a lock-free triple buffer through
/// which it publishes ground truth to other threads.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>

namespace dualarm::hostsim {

/// Calls `tick(n)` every `period_s` (n = 0, 1, ...) until stop(). A late tick is run at once (no
/// ticks are skipped, so simulated time stays n * period_s); lateness is counted.
class PeriodicThread {
 public:
  PeriodicThread(std::function<void(std::uint64_t)> tick, double period_s);
  ~PeriodicThread();
  PeriodicThread(const PeriodicThread&) = delete;
  PeriodicThread& operator=(const PeriodicThread&) = delete;

  /// Starts the thread; `fifo_priority` > 0 asks for SCHED_FIFO (silently normal if refused).
  void start(int fifo_priority = 0);
  /// Stops after the current tick and joins. Idempotent.
  void stop();
  [[nodiscard]] std::uint64_t ticks() const noexcept { return ticks_.load(std::memory_order_acquire); }
  [[nodiscard]] std::uint64_t late_ticks() const noexcept { return late_.load(std::memory_order_relaxed); }

 private:
  std::function<void(std::uint64_t)> tick_;
  std::int64_t period_ns_;
  std::atomic<bool> run_{false};
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> late_{0};
  std::thread thread_;
};

/// Single writer, single reader, lock-free: the reader always gets the newest complete value.
/// T must be trivially copyable. @note Real-time safe on both sides.
template <typename T>
class TripleBuffer {
 public:
  void write(const T& v) noexcept {
    buffers_[back_] = v;
    const std::uint8_t prev = middle_.exchange(static_cast<std::uint8_t>(back_ | kDirty), std::memory_order_acq_rel);
    back_ = prev & kIndex;
  }
  /// @return false if nothing new since the last read (`out` untouched).
  bool read(T& out) noexcept {
    if ((middle_.load(std::memory_order_acquire) & kDirty) == 0) return false;
    const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    out = buffers_[front_];
    return true;
  }

 private:
  static constexpr std::uint8_t kDirty = 0x4;
  static constexpr std::uint8_t kIndex = 0x3;
  std::array<T, 3> buffers_{};
  std::uint8_t back_ = 0;
  std::uint8_t front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace dualarm::hostsim
