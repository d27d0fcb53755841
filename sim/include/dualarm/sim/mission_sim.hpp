#pragma once
/// @file The whole scenario in lockstep (`dualarm sim` with no --scenario, and --scenario pick):
/// the mission cycle (firmware/mission.hpp) against the simulated world (hostsim::GraspWorld),
/// the simulated wrist cameras and their pipelines (or ground-truth vision), and the operator feed.
#include <dualarm/firmware/mission.hpp>
#include <dualarm/hostsim/grasp_world.hpp>
#include <dualarm/sim/faults.hpp>
#include <dualarm/sim/grasp_sim.hpp>
#include <dualarm/sim/locate_sim.hpp>

#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::sim {

/// The operator in a lockstep run: a skeleton source and the hook that moves its clock (the
/// simulated operator, or a replayed recording). Its time starts when the supervisor first
/// reaches kReady (the operator steps in once the object is held at home).
struct OperatorFeed {
  control::SkeletonSource* source = nullptr;
  std::function<void(std::int64_t)> advance_to;  ///< the feed's own time [ns]
  double duration_s = 0.0;                       ///< the script's length [s]
  std::string name;                              ///< for the summary
};

struct MissionSimOptions {
  config::ObjectParams object{};
  control::TagLayout layout{};
  std::optional<control::Transform> X_BO;  ///< placement; default_placement() if unset
  std::uint64_t seed = 1;
  OperatorFeed operator_feed{};
  /// `sim --scenario pick`: no operator; once the object is held at home it goes through the
  /// setpoints sequence of Fig. 19 (setpoints_waypoints() from the home pose), and the run
  /// completes when the last waypoint has been held.
  bool pick = false;
  std::vector<InjectedFault> faults;
  bool compensation = true;
  hostsim::GraspWorldParams world{};
  firmware::GraspCycleOptions cycle{};
  firmware::MissionParams mission{};
  vision::OperatorPipelineParams operator_pipeline{};
  double back_m = 0.12;
  /// Fault times (InjectedFault::t_s) count from the first entry into this state.
  control::MissionState faults_from = control::MissionState::kLocate;
  control::VisualServoParams servo{};
  firmware::LocateGate gate{};
  hostsim::CameraEffects effects{};
  /// Vision from the simulator's truth instead of rendered frames through the two pipelines: each
  /// frame, every plane a camera would see (>= 3 of its tags facing it and inside the image) at its
  /// true pose, with the same timing and latency. For what comes after locate (the loop-break
  /// tests) and quick runs; the cameras' path is tested by the locate and whole-scenario tests.
  bool ground_truth_vision = false;
  int frame_cycles = 17;
  double latency_s = 0.060;
  double operator_latency_s = 0.040;  ///< capture to the cycle, on top of the stream's own
  double max_time_s = 150.0;
  double linger_s = 0.5;  ///< keep cycling this long after exit or a loop break [s]
  std::string log_path;
  std::FILE* progress = nullptr;
  MissionSimOptions() { effects.supersample = 2; }
};

struct MissionTransition {
  double t_s = 0.0;
  std::string from, to, event, cause;
};

struct MissionSummary {
  std::string status = "incomplete";  ///< completed | loop_break | incomplete
  std::string object, operator_name;
  std::string final_state, cause = "none", reaction = "none";
  std::vector<MissionTransition> transitions;
  std::array<double, control::kNumMissionStates> time_in_state_s{};
  std::vector<DetectedFault> faults;
  double squeeze_error_rms_n = 0.0, squeeze_error_max_n = 0.0;    ///< while carried (lift .. release)
  double tracking_error_rms_m = 0.0, tracking_error_max_m = 0.0;  ///< teleop: true object vs command
  double tracking_error_rms_rad = 0.0, tracking_error_max_rad = 0.0;
  double operator_travel_m = 0.0;  ///< how far the command moved the object in teleoperation
  std::array<std::uint32_t, static_cast<std::size_t>(control::OperatorEvent::kCount)> gestures{};
  std::uint32_t gestures_ignored = 0;
  double weight_estimate_n = 0.0, weight_true_n = 0.0;
  double estimate_err_m = 0.0;  ///< vision's object estimate at the end of locate vs truth
  double simulated_time_s = 0.0, wall_time_s = 0.0;
  std::uint64_t cycles = 0, telemetry_written = 0, telemetry_dropped = 0;
  double compute_p50_us = 0.0, compute_p99_us = 0.0;
};

/// Runs the whole scenario in lockstep. @throws std::invalid_argument / std::runtime_error at
/// start-up, or if a vision or operator thread stops delivering.
[[nodiscard]] MissionSummary run_mission_sim(const control::DualArmModel& model, const MissionSimOptions& options);

}  // namespace dualarm::sim
