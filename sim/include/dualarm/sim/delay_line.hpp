#pragma once
/// @file A fixed-capacity FIFO of items waiting for their delivery time: the modelled latency
/// between a lower-priority thread (vision, the operator) and the cycle in lockstep runs.
/// No allocation; a full line refuses the item.

#include <array>
#include <cstddef>
#include <cstdint>

namespace dualarm::sim {

/// `kTime` names the item's capture time [ns]; an item is due at capture + latency.
template <typename T, std::size_t N, std::int64_t T::*kTime>
struct DelayLine {
  std::array<T, N> items{};
  std::size_t head = 0, size = 0;
  /// @return false if the line is full (the item is dropped).
  bool push(const T& item) noexcept {
    if (size == items.size()) return false;
    items[(head + size) % items.size()] = item;
    ++size;
    return true;
  }
  /// Moves every item due at now_ns into `q` (anything with try_push(const T&)).
  template <typename Queue>
  void deliver(std::int64_t now_ns, std::int64_t latency_ns, Queue& q) noexcept {
    while (size > 0 && items[head].*kTime + latency_ns <= now_ns) {
      (void)q.try_push(items[head]);
      head = (head + 1) % items.size();
      --size;
    }
  }
};

}  // namespace dualarm::sim
