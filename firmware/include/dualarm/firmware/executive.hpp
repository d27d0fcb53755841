#pragma once
/// @file The free-motion phase of the 500 Hz cycle: one ControlCycle::step() is one 2 ms HSC
/// period on the shared CycleCore: read the joint angles, forward kinematics, task-space control
/// with limits, NaN guard, write the 15 increments, push one telemetry row. The runners
/// (runner.hpp) call it on a simulated clock or on the wall clock.

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/firmware/cycle_core.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/firmware/timing.hpp>

#include <array>
#include <cstdint>

namespace dualarm::firmware {

struct CycleOptions {
  control::TaskControlParams control{};
  int stale_cycles_max = 20;  ///< cycles without fresh data before kLinkStale (40 ms at 500 Hz)
};

/// What one step() did.
struct CycleResult {
  control::Status control_status = control::Status::kOk;
  control::LinkStatus read_status = control::LinkStatus::kOk;
  control::LinkStatus write_status = control::LinkStatus::kOk;
  CycleFault fault = CycleFault::kNone;  ///< latched fault, if any
  std::array<double, control::kNumArms> pos_err_m{};
  std::array<double, control::kNumArms> rot_err_rad{};
};

/// Fills the motion columns of a telemetry row (all but the grasp ones) from one cycle; `compute_us`
/// NaN when not logged. @note Real-time safe: no allocation, no locks, no throw.
void fill_motion_row(TelemetryRow& row, std::uint64_t cycle, const CycleClock& clock, const CycleResult& res,
                     const control::JointMeasurement& meas, const control::Vector15d& q_cmd,
                     const control::Vector15d& dq, const control::TaskControlOutput& out, std::uint32_t flags,
                     double compute_us) noexcept;

/// Free motion to a pair of tool poses. Constructed at start-up; start() after the core's
/// initialize() (or when it takes the robot over); step() on the cycle.
class ControlCycle {
 public:
  /// The core (and through it the model and the link) must outlive the cycle.
  ControlCycle(CycleCore& core, const control::TaskControlParams& control);

  /// Holds where the robot is (the target becomes the current tool poses). @note Real-time safe.
  void start() noexcept;

  /// Replaces the target (between cycles, on the cycle thread). @note Real-time safe.
  void set_target(const control::TaskTarget& target) noexcept { target_ = target; }

  /// One cycle. @param log_compute_time write the measured compute time into the telemetry row
  /// (off in lockstep so that logs stay bit-identical; the time is still measured).
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] CycleResult step(const CycleClock& clock, bool log_compute_time) noexcept;

  const CycleCore& core() const noexcept { return core_; }
  const control::Vector15d& q_cmd() const noexcept { return core_.q_cmd(); }
  const control::Vector15d& q_measured() const noexcept { return core_.measurement().q_rad; }
  const control::KinematicsData& kinematics() const noexcept { return core_.kinematics(); }
  const control::TaskControlOutput& last_output() const noexcept { return out_; }
  CycleFault fault() const noexcept { return core_.fault(); }
  std::uint64_t cycles() const noexcept { return cycles_; }
  std::uint64_t telemetry_dropped() const noexcept { return core_.telemetry_dropped(); }
  std::uint64_t nonfinite_guarded() const noexcept { return core_.nonfinite_guarded(); }
  const TimingStats& timing() const noexcept { return core_.timing(); }

 private:
  CycleCore& core_;
  control::TaskSpaceController controller_;
  control::TaskControlOutput out_{};
  control::TaskTarget target_{};
  std::uint64_t cycles_ = 0;
};

}  // namespace dualarm::firmware
