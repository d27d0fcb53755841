#pragma once
/// @file `dualarm sim --scenario grasp|setpoints|tilt|sinusoid`: the grasp scenarios of the paper
/// (Sec. VI.B, Figs. 19-22) in lockstep against the simulated robot, object and F/T sensors.
/// Tools start aligned with the object's contacts (visual servoing comes with the Vision issue).

#include <dualarm/sim/faults.hpp>
#include <dualarm/sim/object_plan.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/realtime.hpp>
#include <dualarm/sim/wire_rig.hpp>
#include <dualarm/hostsim/grasp_world.hpp>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::sim {

struct GraspSimOptions {
  std::string scenario = "grasp";  ///< grasp | setpoints | tilt | sinusoid
  config::ObjectParams object{};
  bool compensation = true;  ///< load compensation (eq. 16) on or off
  std::vector<InjectedFault> faults;
  hostsim::GraspWorldParams world{};
  firmware::GraspCycleOptions cycle{};
  std::string log_path;
  bool auto_squeeze_gain = true;  ///< cap K_f by the object's stiffness at the set-point
  double gap_m = 0.015;           ///< pad-to-surface distance at the start of the approach [m]
  std::FILE* progress = nullptr;
  /// Run the simulator behind the real protocols (HSC and RDT on loopback, its own thread and
  /// clock) and the cycle on the wall clock at 500 Hz; wire faults allowed. Default: lockstep.
  bool wire = false;
  WireRigOptions wire_options{};
  /// With wire: the cycle thread's real-time set-up (warn policy: runs without it if refused).
  firmware::RealtimeRequest realtime_request{firmware::RealtimePolicy::kWarn, true, 256 * 1024, -1, 80, -1};
};

struct DetectedFault {
  std::string code;
  std::string cause;  ///< which rule fired (slip and crush)
  double t_s = 0.0;
  double detected_after_ms = -1.0;  ///< after the injected fault's onset; -1 if none injected
};

struct GraspSimSummary {
  std::string status = "ok";  ///< "ok" or "fault"
  std::string scenario, object;
  bool grasped = false, lifted = false, completed = false;
  std::vector<DetectedFault> faults;
  std::string cycle_fault = "none";
  double squeeze_error_rms_n = 0.0, squeeze_error_max_n = 0.0;  ///< after the squeeze settles
  double pose_error_final_m = 0.0, pose_error_final_rad = 0.0;  ///< true object vs its target
  double slip_m = 0.0;                                          ///< total pad slip on the object
  double weight_estimate_n = 0.0, weight_true_n = 0.0;
  double t_grasp_s = -1.0, t_lift_s = -1.0, simulated_time_s = 0.0, wall_time_s = 0.0;
  std::uint64_t cycles = 0;
  double compute_p50_us = 0.0, compute_p99_us = 0.0;
  std::uint64_t telemetry_written = 0;
  std::uint64_t telemetry_dropped = 0;
  bool wire = false;
  WireSummary wire_summary{};         ///< with wire
  std::uint64_t deadline_misses = 0;  ///< with wire (wall clock): late + skipped cycles
};

/// Applies to the world every fault of `pending` whose time (t_s) has come at `t_s`, and removes
/// it: slip (friction x 0.1), crush (stiffness x 6), ft-stale and ft-bias (+15 N along z) on the
/// left sensor, robot-silent (the robot stops answering; lockstep only). Wire faults are not the
/// world's (WireRig applies them).
void apply_due_world_faults(hostsim::GraspWorld& world, std::vector<InjectedFault>& pending, double t_s);

/// The setpoints sequence of Fig. 19 after a lift to X_lift: tilt 36 deg about x_B and rise 8 cm,
/// tilt back through -72 deg and shift 4 cm, then turn 25 deg about z_B lower and to the side.
[[nodiscard]] std::vector<ObjectWaypoint> setpoints_waypoints(const control::Transform& X_lift);

[[nodiscard]] GraspSimSummary run_grasp_sim(const control::DualArmModel& model, const GraspSimOptions& options);

}  // namespace dualarm::sim
