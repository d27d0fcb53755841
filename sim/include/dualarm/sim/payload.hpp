#pragma once
/// @file Work done once per cycle by a periodic loop (the jitter tool runs one of these).

#include <memory>

namespace dualarm::sim {

/// One cycle's work, called from the periodic thread.
class CyclePayload {
 public:
  virtual ~CyclePayload() = default;
  /// Runs one cycle. @note Real-time safe: no allocation, no locks, no throw.
  virtual void run_once() noexcept = 0;
};

/// The real control cycle (kinematics, task-space control, limits, telemetry) against the
/// built-in simulated SDA10, driving toward the default target and back. Allocates at creation.
[[nodiscard]] std::unique_ptr<CyclePayload> make_simulated_cycle_payload();

}  // namespace dualarm::sim
