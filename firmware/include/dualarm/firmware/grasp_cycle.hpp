#pragma once
/// @file The grasp cycle: the 500 Hz cycle of ControlCycle extended with the wrist F/T sensors,
/// the approach (constant velocity along the pad normals until contact), the hybrid motion/force
/// law of eq. 14 (object-frame task, squeeze, per-arm correction) with load compensation (eqs.
/// 15-17), and the grasp monitors. Phases are commanded between cycles by the caller (a grasp
/// scenario's script, or MissionCycle for the supervisor); the cycle only executes them.
///
/// The law while grasping, in one damped solve (TaskSpaceController::solve):
///   rhs    = K sat(e_O) + K_c e_c - [0; v_sq,L; 0; v_sq,R]
///   qdot   = -J_a^+ (rhs + walls) - gamma_q grad rho_q,  J_a = V J with V from the object error
/// The errors come from the measured configuration; J and the lever arms of the rigid map from the
/// commanded one, where the robot executes the increment (docs/force-control.md, "The rigid map").
/// e_O: eq. 10 saturated and mapped rigidly (rigid_object_task_rhs), e_c: eq. 13 (correction_error), v_sq: eq. 6/7 with the
/// set-points of eq. 16 (squeeze_setpoints, weight from LoadEstimator when compensation is on).

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/control/force_control.hpp>
#include <dualarm/control/ft_source.hpp>
#include <dualarm/control/grasp.hpp>
#include <dualarm/control/grasp_monitor.hpp>
#include <dualarm/firmware/executive.hpp>

namespace dualarm::firmware {

/// kHold: tool poses held (no force control). kRelease: the pads back off along their normals to
/// the poses start_release() set, without force control.
enum class GraspPhase : std::uint8_t { kHold = 0, kApproach, kGrasp, kRelease };
const char* to_string(GraspPhase p) noexcept;

struct GraspCycleOptions {
  CycleOptions cycle{};  ///< task-space gains, limits, link staleness
  control::SqueezeParams squeeze{};
  control::LoadEstimatorParams load{};
  control::GraspMonitorParams monitor{};
  bool load_compensation = true;      ///< eq. 16 with the weight estimate; off: eta_g = 0
  double approach_speed_m_s = 0.004;  ///< along each pad normal until contact [m/s]
  double contact_force_n = 3.0;       ///< approach ends per arm at this normal force [N]
  /// A pad that has moved this far along its normal without contact stops there and the approach
  /// is exhausted (nothing to grasp where vision put it): the pads never close on air. The
  /// locate hand-over leaves 25 mm to the contact (VisualServoParams::standoff_m), the grasp
  /// scenarios 15 mm; a soft object takes up to ~10 mm more to reach contact_force_n [m].
  double approach_travel_max_m = 0.05;
  double correction_gain_1_s = 0.5;                                 ///< K_c of eq. 14 [1/s]
  std::array<control::Transform, control::kNumArms> X_FS{};         ///< sensor frames in the flanges
  std::array<control::ToolLoad, control::kNumArms> tools{};         ///< tool below each sensor
  control::Vector3d g_B{0.0, 0.0, -config::kStandardGravity_m_s2};  ///< gravity [m/s^2] (mission_factory sets it)
};

/// What one step did, for the caller's scenario logic.
struct GraspCycleResult {
  CycleResult base{};
  GraspPhase phase = GraspPhase::kHold;
  std::array<bool, control::kNumArms> in_contact{};
  bool approach_exhausted = false;  ///< kApproach: a pad travelled approach_travel_max_m without contact
  control::SqueezeOutput squeeze{};
  control::SqueezeSetpoints setpoints{};
  double object_position_error_m = 0.0;
  double object_rotation_error_rad = 0.0;
  bool grasp_fault = false;
  double release_error_m = 0.0;  ///< kRelease: largest pad distance from its release pose [m]
};

class GraspCycle {
 public:
  /// The core (and through it the model and the robot link) and `ft` must outlive the cycle.
  /// @throws std::invalid_argument for invalid squeeze parameters.
  GraspCycle(CycleCore& core, control::FtSource& ft, const GraspCycleOptions& options);

  /// Takes the robot where the core has it (after the core's initialize(), or from the phase that
  /// drove it so far): the tool poses are held where commanded (phase kHold, no force control),
  /// each F/T sensor is read once. @note Real-time safe.
  void start() noexcept;

  // Commands, between cycles on the cycle thread. @note Real-time safe.
  /// Approach: each pad moves along its normal at approach_speed until its contact force is
  /// reached; when both are in contact the grasp offsets are captured against X_BO_at_grasp and the
  /// phase becomes kGrasp with the object held where it is. A pad without contact after
  /// approach_travel_max_m stops (result: approach_exhausted); the other goes on to its contact.
  void start_approach(const control::Transform& X_BO_at_grasp) noexcept;
  void set_object_target(const control::Transform& X_BO_desired) noexcept { X_BO_d_ = X_BO_desired; }
  /// The object is carried by the pads (after lift-off): gates the monitors' support rule and the
  /// online weight estimate.
  void set_lifted(bool lifted) noexcept;
  /// kConstant load estimate: start averaging now (the paper: once, after lift).
  void latch_weight() noexcept { load_.latch(); }
  /// Simulation only: the true object pose, copied into telemetry next to the estimate.
  void set_truth(const control::Transform& X_BO_true) noexcept { X_BO_true_ = X_BO_true; }

  // For the supervisor (firmware/mission.hpp). @note Real-time safe.
  /// Holds the tool poses where they are measured now (phase kHold: no force control).
  void hold_here() noexcept;
  /// Release: phase kRelease, each pad backs off `distance_m` along its normal from where it is.
  void start_release(double distance_m) noexcept;
  /// The squeeze set-point eta_s [N] (eq. 16) from now on (the crush reaction eases it).
  void set_squeeze_setpoint(double setpoint_n) noexcept { options_.squeeze.setpoint_n = setpoint_n; }
  double squeeze_setpoint_n() const noexcept { return options_.squeeze.setpoint_n; }
  /// What the next telemetry rows carry besides the cycle's own data: the run's cycle index (a
  /// mission counts cycles across its sub-cycles), the supervisor state and the object's command.
  void annotate(std::uint64_t cycle, std::uint8_t sup_state, const control::Transform& X_BO_cmd) noexcept {
    annotated_ = true;
    ann_cycle_ = cycle;
    ann_state_ = sup_state;
    ann_X_cmd_ = X_BO_cmd;
  }
  const control::Vector15d& q_command() const noexcept { return core_.q_cmd(); }
  const control::JointMeasurement& measurement() const noexcept { return core_.measurement(); }

  /// One cycle. @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] GraspCycleResult step(const CycleClock& clock, bool log_compute_time) noexcept;

  GraspPhase phase() const noexcept { return phase_; }
  const control::GraspFaults& grasp_faults() const noexcept { return monitor_.faults(); }
  const control::Transform& object_estimate() const noexcept { return X_BO_hat_; }
  const control::Transform& object_target() const noexcept { return X_BO_d_; }
  double weight_estimate_n() const noexcept { return load_.weight_n(); }
  CycleFault fault() const noexcept { return core_.fault(); }
  std::uint64_t cycles() const noexcept { return cycles_; }
  std::uint64_t telemetry_dropped() const noexcept { return core_.telemetry_dropped(); }
  const control::Vector15d& q_measured() const noexcept { return core_.measurement().q_rad; }
  const control::KinematicsData& kinematics() const noexcept { return core_.kinematics(); }
  const TimingStats& timing() const noexcept { return core_.timing(); }

 private:
  CycleCore& core_;
  control::FtSource& ft_;
  GraspCycleOptions options_;
  control::TaskSpaceController controller_;
  control::LoadEstimator load_;
  control::GraspMonitor monitor_;
  std::array<control::FtMeasurement, control::kNumArms> ft_meas_{};
  std::array<std::int64_t, control::kNumArms> ft_last_fresh_ns_{};
  control::TaskControlOutput out_{};
  control::Vector12d grasp_rhs_ = control::Vector12d::Zero();
  std::array<control::Transform, control::kNumArms> X_hold_{};
  control::GraspOffsets offsets_{};
  control::Transform X_BO_grasp_{};
  control::Transform X_BO_d_{};
  control::Transform X_BO_hat_{};
  control::Transform X_BO_true_{};
  GraspPhase phase_ = GraspPhase::kHold;
  std::array<control::Transform, control::kNumArms> X_release_{};
  bool annotated_ = false;
  std::uint64_t ann_cycle_ = 0;
  std::uint8_t ann_state_ = 0;
  control::Transform ann_X_cmd_{};
  std::array<bool, control::kNumArms> in_contact_{};
  std::array<bool, control::kNumArms> exhausted_{};
  std::array<control::Vector3d, control::kNumArms> p_approach_start_{};
  bool lifted_ = false;
  double prev_separation_m_ = 0.0;
  // The robot's own clock: its state sequence, unwrapped (one count per robot period).
  std::uint32_t last_robot_sequence_ = 0;
  std::uint64_t robot_ticks_ = 0;
  std::uint64_t cycles_ = 0;
};

}  // namespace dualarm::firmware
