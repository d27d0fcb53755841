#pragma once
/// @file The task supervisor: the finite state machine of the paper's Fig. 11 (Sec. V.D), with its
/// loop breaks. Pure logic: the executive gathers a SupervisorInput each cycle (what the locate
/// and grasp cycles, the monitors, the links and the operator's gesture queue say), the supervisor
/// commits at most one transition and returns the state and the reaction the executive must
/// apply. The transition table and every reaction are fixed at compile time; targets a state
/// needs (the home pose, the release pose) are prepared at start-up by the executive, so a mode
/// switch on the cycle is a constant-time assignment. docs/operator.md has the tables.
///
/// Gestures (paper, Sec. V.D): start and exit = left leg kick, pause = hands together, home and
/// release = hands far apart; which one a gesture means depends on the state:
///   ready    + kick  -> teleop (start)        ready  + apart -> release
///   teleop   + together -> pause              teleop + apart -> home
///   pause    + kick  -> teleop (resume)       pause  + apart -> home
///   released + kick  -> exit
/// Every other gesture is ignored in that state (and counted).

#include <array>
#include <cstdint>

namespace dualarm::control {

enum class MissionState : std::uint8_t {
  kLocate = 0,  ///< visual servoing to the pre-grasp alignment (Sec. V.A)
  kApproach,    ///< pads close along their normals until contact
  kSqueeze,     ///< squeeze settles on the object at rest
  kLift,        ///< the object is lifted; the load estimate is latched
  kHome,        ///< the object moves to the home pose
  kReady,       ///< held at home, waiting for the operator
  kTeleop,      ///< the object follows the operator's hands
  kPause,       ///< teleoperation paused: the object holds where it is
  kRelease,     ///< the object is set down and the pads open
  kReleased,    ///< the pads are open; waiting for the exit gesture
  kExit,        ///< done (normal end)
  kSafeHold,    ///< a loop break: the reaction holds; a person must intervene
  kStopped,     ///< a loop break that stops the robot (nothing more is commanded)
  kCount,
};
inline constexpr std::size_t kNumMissionStates = static_cast<std::size_t>(MissionState::kCount);
const char* to_string(MissionState s) noexcept;

/// One recognised gesture (vision/gestures.hpp produces them).
enum class OperatorEvent : std::uint8_t {
  kNone = 0,
  kKick,           ///< left leg kick: start, resume, exit
  kHandsTogether,  ///< pause
  kHandsApart,     ///< home, release
  kCount,
};
const char* to_string(OperatorEvent e) noexcept;

/// Why a loop broke (Fig. 11: object not found, slip, crush; additions: the links, the sensors).
enum class BreakCause : std::uint8_t {
  kNone = 0,
  kObjectNotFound,  ///< no alignment within locate_timeout_s
  kGraspFailed,     ///< no contact on both pads within approach_timeout_s, or a pad's travel exhausted
  kSlip,
  kCrush,
  kContactLost,
  kSensorFault,      ///< F/T stale, saturated or invalid
  kForceRegulation,  ///< the squeeze error stayed beyond its bound
  kRobotLinkLost,
  kTargetNotReached,         ///< lift, home or release did not finish within motion_timeout_s
  kControlFault,             ///< the controller failed (non-finite or singular solve): stop
  kRobotMeasurementInvalid,  ///< the robot's joint angles came non-finite: stop
  kCount,
};
const char* to_string(BreakCause c) noexcept;

/// What the executive must do in the current state.
enum class Reaction : std::uint8_t {
  kNone = 0,         ///< the state's normal behaviour
  kHoldPosition,     ///< hold the tool poses where they are (no force control)
  kHoldKeepSqueeze,  ///< freeze the object's target at its estimate, keep the squeeze law
  kEaseSqueeze,      ///< freeze the object's target and lower the squeeze set-point to ease_fraction
  kStop,             ///< send nothing more; the robot's watchdog stops it
  kCount,
};
const char* to_string(Reaction r) noexcept;

struct SupervisorParams {
  double locate_timeout_s = 12.0;    ///< kLocate -> kStopped(object_not_found) after this [s]
  double approach_timeout_s = 25.0;  ///< kApproach -> kSafeHold(grasp_failed) after this [s]
  double motion_timeout_s = 30.0;    ///< kLift, kHome, kRelease -> kSafeHold(target_not_reached) [s]
  double ease_fraction = 0.5;        ///< kEaseSqueeze: set-point fraction [-]
};

/// What the executive saw this cycle. All flags are about the current state's work.
struct SupervisorInput {
  double t_s = 0.0;                 ///< cycle time [s], non-decreasing
  bool aligned = false;             ///< kLocate: both tools within tolerance of the pre-grasp poses
  bool in_contact = false;          ///< kApproach: both pads in contact (the grasp phase began)
  bool approach_exhausted = false;  ///< kApproach: a pad travelled its limit without contact (grasp_failed at once)
  bool squeeze_settled = false;     ///< kSqueeze: squeeze error within its band long enough
  bool lifted = false;              ///< kLift: lifted and the weight latched
  bool at_target = false;           ///< kHome: at home; kRelease: the pads are open
  OperatorEvent event = OperatorEvent::kNone;  ///< a gesture recognised since the last cycle
  bool operator_tracked = true;                ///< the operator's skeleton is tracked (kTeleop needs it)
  // Loop breaks (latched by the monitors and links; the first one wins).
  bool slip = false, crush = false, contact_lost = false, sensor_fault = false;
  bool force_regulation = false, robot_link_lost = false, control_fault = false;
  bool robot_measurement_invalid = false;  ///< the cycle latched a non-finite joint measurement
};

struct SupervisorOutput {
  MissionState state = MissionState::kLocate;
  MissionState previous = MissionState::kLocate;
  bool changed = false;  ///< a transition was committed this cycle
  Reaction reaction = Reaction::kNone;
  BreakCause cause = BreakCause::kNone;           ///< set once a loop broke
  OperatorEvent accepted = OperatorEvent::kNone;  ///< the gesture that made the transition
};

/// The Fig. 11 state machine. Construct at start-up; step() is real-time safe.
class Supervisor {
 public:
  explicit Supervisor(const SupervisorParams& params = {}) noexcept : params_(params) {}

  /// One cycle: loop breaks first (any state but kExit, kStopped), then timeouts, then the
  /// state's own transition (at most one per cycle).
  /// @note Real-time safe: no allocation, no locks, no throw.
  SupervisorOutput step(const SupervisorInput& in) noexcept;

  MissionState state() const noexcept { return state_; }
  BreakCause cause() const noexcept { return cause_; }
  Reaction reaction() const noexcept { return reaction_; }
  /// Time entered into the current state [s].
  double entered_s() const noexcept { return entered_s_; }
  /// Seconds spent in each state so far (updated every step).
  const std::array<double, kNumMissionStates>& time_in_state_s() const noexcept { return time_in_state_; }
  /// Transitions committed so far.
  std::uint32_t transitions() const noexcept { return transitions_; }
  /// Gestures that meant nothing in the state they came in.
  std::uint32_t ignored_events() const noexcept { return ignored_events_; }
  bool finished() const noexcept {
    return state_ == MissionState::kExit || state_ == MissionState::kStopped || state_ == MissionState::kSafeHold;
  }

  /// The state a gesture leads to from `s`, or `s` if it means nothing there (the table above).
  static MissionState on_event(MissionState s, OperatorEvent e) noexcept;
  /// The reaction of a loop break, and whether it stops the robot (kStopped) or holds (kSafeHold).
  static Reaction reaction_of(BreakCause c) noexcept;

 private:
  void enter(MissionState s, double t_s, SupervisorOutput& out) noexcept;
  SupervisorParams params_;
  MissionState state_ = MissionState::kLocate;
  BreakCause cause_ = BreakCause::kNone;
  Reaction reaction_ = Reaction::kNone;
  double entered_s_ = 0.0;
  double last_t_s_ = 0.0;
  bool started_ = false;
  std::array<double, kNumMissionStates> time_in_state_{};
  std::uint32_t transitions_ = 0;
  std::uint32_t ignored_events_ = 0;
};

}  // namespace dualarm::control
