#pragma once
/// @file The paper's whole scenario (Sec. V.D, VI, Figs. 11, 12, 23): the supervisor
/// (control/supervisor.hpp) sequences visual servoing (LocateCycle), approach, squeeze, lift and
/// home (GraspCycle), then the operator's teleoperation, pause, home and release, and breaks out
/// on any fault with the reaction of docs/operator.md. Every mission is this cycle, built by
/// make_mission() (mission_factory.hpp): `dualarm run`, and `dualarm sim`'s whole scenario, pick,
/// locate and grasp scenarios (an object of known pose skips locate: MissionParams::X_BO_known).
///
/// MissionCycle is the 500 Hz cycle: it reads the two vision queues and the operator queue (all
/// lock-free, filled by lower-priority threads), runs the sub-cycle of the current state, feeds
/// the supervisor and commits its transition on the cycle. Everything a transition needs (the
/// home pose, the lift height, the release distance) is fixed at construction, so a mode switch is
/// a few assignments. Real-time safe after construction.

#include <dualarm/control/supervisor.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/locate_cycle.hpp>
#include <dualarm/vision/operator_pipeline.hpp>
#include <dualarm/vision/teleop.hpp>

#include <cstdint>
#include <optional>

namespace dualarm::firmware {

struct MissionParams {
  control::SupervisorParams supervisor{};
  vision::TeleopParams teleop{};
  double align_tol_pos_m = 0.003;  ///< locate -> approach: both tools within this of the estimate's pre-grasp poses
  double align_tol_rot_rad = 0.03;
  double align_settle_s = 0.3;  ///< ... for this long [s]
  double squeeze_band_n = 1.0;  ///< squeeze settled: |e| below this for squeeze_settle_s
  double squeeze_settle_s = 0.3;
  double squeeze_max_s = 4.0;  ///< lift anyway after this long in squeeze
  double lift_m = 0.10;        ///< lift height over the grasp pose [m]
  /// Every commanded object motion (lift, home, set-down) moves its command towards the goal at
  /// most this fast; teleoperation has its own limits (vision::TeleopParams).
  double max_speed_m_s = 0.08, max_rate_rad_s = 0.4;
  double at_target_m = 0.004, at_target_rad = 0.015, at_target_settle_s = 0.3;
  double release_distance_m = 0.03;  ///< pads back off this far along their normals [m]
  double release_tol_m = 0.004;
  /// Home: where the object is carried after the lift and between teleoperation sessions.
  control::Transform X_BO_home{};
  /// Where the object is set down before the pads open (its height on the table) [m]
  double table_z_m = 0.0;
  /// The object's pose when it is known without vision (a fixture; the grasp scenarios, whose pads
  /// start facing the contacts): locate is then skipped. The arms hold for known_object_wait_s,
  /// then the approach starts towards this pose.
  std::optional<control::Transform> X_BO_known;
  double known_object_wait_s = 0.2;  ///< [s]
};

/// Per-cycle result, for the runner's logic and statistics.
struct MissionStep {
  control::SupervisorOutput sup{};
  bool grasp_cycle = false;  ///< the grasp cycle ran (else the locate cycle)
  GraspCycleResult grasp{};
  LocateCycleResult locate{};
  bool tracked = false;           ///< the operator is tracked (last command)
  control::Transform X_BO_cmd{};  ///< the object's command (grasp states)
};

/// The whole scenario's cycle. Construct at start-up (may throw); step() is real-time safe.
class MissionCycle {
 public:
  /// One robot (`link`, with the core's staleness rule grasp_options.cycle.stale_cycles_max), two
  /// F/T sensors (`ft`), the tag layout and servo view of the object, the grasp's options, the
  /// cameras' intrinsics, the mission's parameters. `ring`: telemetry, or nullptr.
  MissionCycle(const control::DualArmModel& model, control::RobotLink& link, control::FtSource& ft,
               const control::TagLayout& layout, const control::ServoObject& object,
               const control::VisualServoParams& servo, const GraspCycleOptions& grasp_options,
               const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics, const MissionParams& params,
               TelemetryRing* ring, LocateGate gate = {});

  /// Reads the first measurement. @return false if the link gave none.
  [[nodiscard]] bool initialize();

  /// One cycle at time `clock.t_s` (`clock.t_ns` the same in ns).
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] MissionStep step(const CycleClock& clock, vision::ResultQueue& left, vision::ResultQueue& right,
                                 vision::OperatorQueue& operator_commands, bool log_compute_time) noexcept;

  void set_truth(const control::Transform& X_BO_true) noexcept { grasp_.set_truth(X_BO_true); }
  /// In kReady: move the object to X_BO (rate-limited), for scripted motions without an operator
  /// (the pick scenario). @note Real-time safe.
  void set_object_goal(const control::Transform& X_BO) noexcept { X_goal_ = X_BO; }
  /// The command has reached the goal and the object is within the at-target tolerance.
  bool at_goal() const noexcept { return at_goal_; }
  const control::Supervisor& supervisor() const noexcept { return sup_; }
  const GraspCycle& grasp() const noexcept { return grasp_; }
  const LocateCycle& locate() const noexcept { return locate_; }
  const CycleCore& core() const noexcept { return core_; }
  const vision::TeleopMapper& teleop() const noexcept { return teleop_; }
  std::uint64_t cycles() const noexcept { return cycles_; }
  std::uint64_t telemetry_dropped() const noexcept { return core_.telemetry_dropped(); }
  std::uint64_t operator_commands() const noexcept { return operator_commands_; }

 private:
  void enter(control::MissionState s, const control::SupervisorOutput& out) noexcept;
  void react(control::Reaction r) noexcept;

  const control::DualArmModel& model_;
  control::ServoObject object_;
  control::VisualServoParams servo_;
  MissionParams p_;
  double dt_;
  CycleCore core_;
  LocateCycle locate_;
  GraspCycle grasp_;
  control::Supervisor sup_;
  vision::TeleopMapper teleop_;
  vision::HandsPose hands_{};
  bool tracked_ = false;
  control::OperatorEvent pending_event_ = control::OperatorEvent::kNone;
  control::Transform X_cmd_{};   ///< the object's command in the grasp states (rate-limited)
  control::Transform X_goal_{};  ///< where the command is going (lift, home, set-down)
  control::Transform X_lift_{};
  double since_s_ = -1.0;  ///< start of the current settle streak [s]
  double release_since_s_ = -1.0;
  bool release_opening_ = false;  ///< release: set down, now opening
  bool lift_latched_ = false;
  double latch_at_s_ = -1.0;
  bool stopped_ = false;       ///< Reaction::kStop: nothing more is sent
  bool grasp_active_ = false;  ///< the grasp cycle drives the robot (after locate)
  bool at_goal_ = false;
  std::uint64_t cycles_ = 0;
  std::uint64_t operator_commands_ = 0;
};

}  // namespace dualarm::firmware
