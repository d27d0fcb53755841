#include <dualarm/firmware/mission.hpp>

#include <dualarm/firmware/timing.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::MissionState;
using control::OperatorEvent;
using control::Reaction;
using control::Transform;
using control::Vector3d;

namespace {

std::size_t idx(Arm a) noexcept { return static_cast<std::size_t>(control::arm_index(a)); }

// A streak: returns true once `ok` has held for `settle_s`.
bool settled(bool ok, double t, double& since, double settle_s) noexcept {
  if (!ok) {
    since = -1.0;
    return false;
  }
  if (since < 0.0) since = t;
  return t - since >= settle_s;
}

// Moves X towards the goal by at most step_p [m] and step_r [rad]. @return true once there.
bool move_toward(Transform& X, const Transform& goal, double step_p, double step_r) noexcept {
  const Vector3d dp = goal.p - X.p;
  const double d = dp.norm();
  X.p = d > step_p ? Vector3d(X.p + dp * (step_p / d)) : goal.p;
  Eigen::AngleAxisd aa(control::Matrix3d(goal.R * X.R.transpose()));
  const bool rot_there = aa.angle() <= step_r;
  if (rot_there) {
    X.R = goal.R;
  } else {
    aa.angle() = step_r;
    X.R = aa.toRotationMatrix() * X.R;
    X.R = Eigen::Quaterniond(X.R).normalized().toRotationMatrix();
  }
  return d <= step_p && rot_there;
}

}  // namespace

MissionCycle::MissionCycle(const control::DualArmModel& model, control::RobotLink& link, control::FtSource& ft,
                           const control::TagLayout& layout, const control::ServoObject& object,
                           const control::VisualServoParams& servo, const GraspCycleOptions& grasp_options,
                           const std::array<control::CameraIntrinsics, control::kNumArms>& intrinsics,
                           const MissionParams& params, TelemetryRing* ring, LocateGate gate)
    : model_(model),
      object_(object),
      servo_(servo),
      p_(params),
      dt_(grasp_options.cycle.control.period_s),
      core_(model, link, grasp_options.cycle.stale_cycles_max, ring),
      locate_(core_, layout, object, servo, grasp_options.cycle.control, intrinsics, gate),
      grasp_(core_, ft, grasp_options),
      sup_(params.supervisor),
      teleop_(params.teleop) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("mission: the cycle period must be > 0");
  if (p_.X_BO_known) {
    LocateSearch no_search;
    no_search.enabled = false;  // the pose is known: the arms hold until the approach
    locate_.set_search(no_search);
  }
}

bool MissionCycle::initialize() {
  if (!core_.initialize()) return false;
  locate_.start();
  return true;
}

void MissionCycle::react(Reaction r) noexcept {
  switch (r) {
    case Reaction::kNone: break;
    case Reaction::kHoldPosition: grasp_.hold_here(); break;
    case Reaction::kHoldKeepSqueeze:
    case Reaction::kEaseSqueeze:
      if (grasp_.phase() == GraspPhase::kGrasp) {
        X_cmd_ = X_goal_ = grasp_.object_estimate();
        grasp_.set_object_target(X_cmd_);
        if (r == Reaction::kEaseSqueeze)
          grasp_.set_squeeze_setpoint(grasp_.squeeze_setpoint_n() * p_.supervisor.ease_fraction);
      } else {
        grasp_.hold_here();
      }
      break;
    case Reaction::kStop: stopped_ = true; break;
    case Reaction::kCount: break;
  }
}

void MissionCycle::enter(MissionState s, const control::SupervisorOutput& out) noexcept {
  since_s_ = -1.0;
  switch (s) {
    case MissionState::kApproach:
      grasp_.start();  // the robot where locate left it: nothing is handed over, the core is shared
      grasp_active_ = true;
      X_cmd_ = p_.X_BO_known ? *p_.X_BO_known : locate_.filter().estimate();
      grasp_.start_approach(X_cmd_);
      break;
    case MissionState::kSqueeze: X_cmd_ = X_goal_ = grasp_.object_target(); break;
    case MissionState::kLift:
      X_cmd_ = grasp_.object_target();
      X_lift_ = X_cmd_;
      X_lift_.p.z() += p_.lift_m;
      X_goal_ = X_lift_;
      latch_at_s_ = -1.0;
      lift_latched_ = false;
      break;
    case MissionState::kHome:
      teleop_.release(X_cmd_);
      X_goal_ = p_.X_BO_home;
      break;
    case MissionState::kReady: X_goal_ = X_cmd_; break;
    case MissionState::kTeleop: teleop_.clutch(X_cmd_, hands_); break;
    case MissionState::kPause:
      teleop_.release(X_cmd_);  // hold the last command: no jump to the (lagging) estimate
      X_goal_ = X_cmd_;
      break;
    case MissionState::kRelease:
      X_goal_ = X_cmd_;
      X_goal_.p.z() = p_.table_z_m;  // set down where it is
      release_opening_ = false;
      release_since_s_ = -1.0;
      break;
    case MissionState::kSafeHold:
    case MissionState::kStopped:
      if (!grasp_active_) {  // from locate, nothing held yet: hold the arms where they are
        grasp_.start();
        grasp_active_ = true;
      }
      react(out.reaction);
      break;
    default: break;
  }
}

namespace {

// The supervisor's view of the core's latched fault: its real cause.
void cycle_fault_input(CycleFault f, control::SupervisorInput& in) noexcept {
  switch (f) {
    case CycleFault::kNone: break;
    case CycleFault::kControl: in.control_fault = true; break;
    case CycleFault::kNonFiniteMeasurement: in.robot_measurement_invalid = true; break;
    case CycleFault::kLinkLost:
    case CycleFault::kLinkStale:
    case CycleFault::kLinkWrite: in.robot_link_lost = true; break;
  }
}

}  // namespace

MissionStep MissionCycle::step(const CycleClock& clock, vision::ResultQueue& left, vision::ResultQueue& right,
                               vision::OperatorQueue& operator_commands, bool log_compute_time) noexcept {
  MissionStep ms;
  const double t = clock.t_s;

  // 1. The operator: every command since the last cycle; the first gesture is kept until used.
  vision::OperatorCommand c;
  while (operator_commands.try_pop(c)) {
    ++operator_commands_;
    tracked_ = c.tracked;
    if (c.hands.valid) hands_ = c.hands;
    if (!c.tracked) hands_.valid = false;
    if (c.event != OperatorEvent::kNone && pending_event_ == OperatorEvent::kNone) pending_event_ = c.event;
  }
  control::SupervisorInput in;
  in.t_s = t;
  in.operator_tracked = tracked_;
  in.event = pending_event_;
  pending_event_ = OperatorEvent::kNone;

  const MissionState s = sup_.state();
  if (stopped_) {
    // Nothing more goes to the robot.
  } else if (!grasp_active_) {
    // 2a. Visual servoing.
    locate_.annotate(cycles_, static_cast<std::uint8_t>(s));
    ms.locate = locate_.step(clock, left, right, log_compute_time);
    cycle_fault_input(ms.locate.fault, in);
    if (p_.X_BO_known) {
      // Nothing to locate: hold (no vision reaches the queues), then approach the known pose.
      in.aligned = t - sup_.entered_s() >= p_.known_object_wait_s;
    } else if (locate_.filter().valid()) {
      const control::TaskTarget target = control::desired_tool_poses(locate_.filter().estimate(), object_,
                                                                     servo_.standoff_m);
      bool within = true;
      for (Arm arm : kArms) {
        const Transform& X = locate_.kinematics().X_BT[idx(arm)];
        within = within && (X.p - target.X_BT[idx(arm)].p).norm() <= p_.align_tol_pos_m &&
                 control::rotation_angle_between(X.R, target.X_BT[idx(arm)].R) <= p_.align_tol_rot_rad;
      }
      in.aligned = settled(within, t, since_s_, p_.align_settle_s);
    }
  } else {
    // 2b. The grasp states: the object's command first, then the cycle.
    ms.grasp_cycle = true;
    bool goal_reached = true;
    switch (s) {
      case MissionState::kLift:
      case MissionState::kHome:
      case MissionState::kReady:
      case MissionState::kPause:
      case MissionState::kSafeHold:
        goal_reached = move_toward(X_cmd_, X_goal_, p_.max_speed_m_s * dt_, p_.max_rate_rad_s * dt_);
        grasp_.set_object_target(X_cmd_);
        break;
      case MissionState::kTeleop:
        X_cmd_ = teleop_.step(hands_, dt_);
        grasp_.set_object_target(X_cmd_);
        break;
      case MissionState::kRelease:
        if (!release_opening_) {
          goal_reached = move_toward(X_cmd_, X_goal_, p_.max_speed_m_s * dt_, p_.max_rate_rad_s * dt_);
          grasp_.set_object_target(X_cmd_);
        }
        break;
      default: break;
    }
    grasp_.annotate(cycles_, static_cast<std::uint8_t>(s), X_cmd_);
    ms.grasp = grasp_.step(clock, log_compute_time);
    const GraspCycleResult& g = ms.grasp;
    const bool at_target = goal_reached && g.object_position_error_m <= p_.at_target_m &&
                           g.object_rotation_error_rad <= p_.at_target_rad;
    at_goal_ = at_target;
    switch (s) {
      case MissionState::kApproach:
        in.in_contact = g.phase == GraspPhase::kGrasp;
        in.approach_exhausted = g.approach_exhausted;
        break;
      case MissionState::kSqueeze: {
        const bool ok = std::abs(g.squeeze.e_L_n) < p_.squeeze_band_n && std::abs(g.squeeze.e_R_n) < p_.squeeze_band_n;
        in.squeeze_settled = settled(ok, t, since_s_, p_.squeeze_settle_s) || t - sup_.entered_s() > p_.squeeze_max_s;
        break;
      }
      case MissionState::kLift:
        if (grasp_.object_estimate().p.z() > X_lift_.p.z() - 0.8 * p_.lift_m) grasp_.set_lifted(true);
        if (goal_reached && g.object_position_error_m < 0.003 && latch_at_s_ < 0.0) latch_at_s_ = t + 0.3;
        if (latch_at_s_ >= 0.0 && t >= latch_at_s_ && !lift_latched_) {
          grasp_.latch_weight();
          lift_latched_ = true;
        }
        in.lifted = lift_latched_;
        break;
      case MissionState::kHome: in.at_target = settled(at_target, t, since_s_, p_.at_target_settle_s); break;
      case MissionState::kRelease:
        if (!release_opening_) {
          // Set down: on the table when the object stops sinking (the table carries it).
          if (settled(at_target || (goal_reached && g.object_position_error_m < 0.012), t, release_since_s_,
                      p_.at_target_settle_s)) {
            grasp_.start_release(p_.release_distance_m);
            release_opening_ = true;
          }
        } else {
          in.at_target = grasp_.phase() == GraspPhase::kRelease && g.release_error_m <= p_.release_tol_m;
        }
        break;
      default: break;
    }
    const control::GraspFaults& f = grasp_.grasp_faults();
    using GF = control::GraspFault;
    const auto active = [&f](GF k) { return f.active[static_cast<std::size_t>(k)]; };
    in.slip = active(GF::kSlip);
    in.crush = active(GF::kCrush);
    in.contact_lost = active(GF::kContactLost);
    in.sensor_fault = active(GF::kFtStale) || active(GF::kFtSaturation) || active(GF::kInvalidInput);
    in.force_regulation = active(GF::kForceRegulation);
    cycle_fault_input(g.base.fault, in);
  }

  // 3. The supervisor commits at most one transition.
  ms.sup = sup_.step(in);
  if (ms.sup.changed) enter(ms.sup.state, ms.sup);
  ms.tracked = tracked_;
  ms.X_BO_cmd = X_cmd_;
  ++cycles_;
  return ms;
}

}  // namespace dualarm::firmware
