#pragma once
// Test support: one phase of the cycle on a core of its own, as a harness builds it (the core
// first, then the phase on it; initialize() reads the first measurement and starts the phase).
#include <dualarm/firmware/executive.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>

namespace dualarm::test_support {

/// Free motion (ControlCycle) on its own core.
struct FreeMotion {
  FreeMotion(const control::DualArmModel& model, control::RobotLink& link, const firmware::CycleOptions& options,
             firmware::TelemetryRing* ring = nullptr)
      : core(model, link, options.stale_cycles_max, ring), cycle(core, options.control) {}
  [[nodiscard]] bool initialize() {
    if (!core.initialize()) return false;
    cycle.start();
    return true;
  }
  firmware::CycleCore core;
  firmware::ControlCycle cycle;
};

/// The grasp phase (GraspCycle) on its own core.
struct Grasping {
  Grasping(const control::DualArmModel& model, control::RobotLink& link, control::FtSource& ft,
           const firmware::GraspCycleOptions& options, firmware::TelemetryRing* ring = nullptr)
      : core(model, link, options.cycle.stale_cycles_max, ring), cycle(core, ft, options) {}
  [[nodiscard]] bool initialize() {
    if (!core.initialize()) return false;
    cycle.start();
    return true;
  }
  firmware::CycleCore core;
  firmware::GraspCycle cycle;
};

}  // namespace dualarm::test_support
