#pragma once
/// @file `dualarm sim`: drive both tools from the home pose to a target pose pair through the
/// real control cycle, against the simulated robot, in lockstep or on the wall clock.

#include <dualarm/control/task_control.hpp>
#include <dualarm/firmware/executive.hpp>
#include <dualarm/firmware/realtime.hpp>
#include <dualarm/sim/wire_rig.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <cstdio>
#include <optional>
#include <string>

namespace dualarm::sim {

/// The built-in target pair: each tool moved 6 cm forward, 3 cm outward and 10 cm up from home,
/// turned 0.15 rad about the vertical (outward) and 0.1 rad about the base y axis.
[[nodiscard]] control::TaskTarget default_target(const control::DualArmModel& model);

struct SimOptions {
  control::TaskTarget target{};                  ///< desired tool poses
  hostsim::PlantParams plant{};                  ///< the simulated robot
  firmware::CycleOptions cycle{};                ///< control gains and limits
  std::optional<control::Vector15d> q0{};        ///< start configuration (default: the model's home)
  std::string log_path;                          ///< CSV telemetry; empty = none
  bool realtime = false;                         ///< wall clock at 1/period instead of lockstep
  firmware::RealtimeRequest realtime_request{};  ///< applied to the cycle thread when realtime
  double max_duration_s = 30.0;                  ///< give up after this much (simulated) time [s]
  double settle_s = 1.0;                         ///< converged = within tolerance this long [s]
  double tolerance_position_m = 1e-3;
  double tolerance_rotation_rad = 0.01;
  std::FILE* progress = nullptr;  ///< progress lines once per simulated second; null = none
  /// The simulated robot behind the HSC protocol on loopback (its own thread and clock); the cycle
  /// talks to it through drivers::HscRobotLink. Implies realtime.
  bool wire = false;
  WireRigOptions wire_options{};
};

struct ArmResult {
  double position_error_m = 0.0;
  double rotation_error_rad = 0.0;
};

struct SimSummary {
  bool converged = false;
  double time_to_converge_s = -1.0;  ///< start of the final in-tolerance stretch; -1 if none
  double simulated_time_s = 0.0;
  double wall_time_s = 0.0;
  std::uint64_t cycles = 0;
  std::array<ArmResult, control::kNumArms> final_error{};
  double max_error_after_converge_m = 0.0;  ///< largest position error once converged
  std::string fault = "none";
  bool realtime = false;
  std::uint64_t deadline_misses = 0;  ///< late + skipped (realtime only)
  std::uint64_t deadline_late = 0;    ///< cycles that finished after the next deadline
  std::uint64_t telemetry_dropped = 0;
  std::uint64_t telemetry_written = 0;
  std::uint64_t velocity_limited_cycles = 0;
  std::uint64_t position_limited_cycles = 0;
  // Cycle statistics [us].
  double compute_p50_us = 0.0, compute_p99_us = 0.0, compute_max_us = 0.0;
  double wake_p50_us = 0.0, wake_p99_us = 0.0, wake_max_us = 0.0;
  double period_min_us = 0.0, period_max_us = 0.0;
  std::string realtime_setup;  ///< one line per set-up step (realtime mode)
  bool realtime_refused = false;
  bool wire = false;
  WireSummary wire_summary{};  ///< with wire
};

/// Runs the scenario. Start-up errors throw (std::invalid_argument / std::runtime_error).
[[nodiscard]] SimSummary run_sim(const control::DualArmModel& model, const SimOptions& options);

}  // namespace dualarm::sim
