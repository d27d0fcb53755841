#include <dualarm/control/supervisor.hpp>

namespace dualarm::control {

const char* to_string(MissionState s) noexcept {
  switch (s) {
    case MissionState::kLocate: return "locate";
    case MissionState::kApproach: return "approach";
    case MissionState::kSqueeze: return "squeeze";
    case MissionState::kLift: return "lift";
    case MissionState::kHome: return "home";
    case MissionState::kReady: return "ready";
    case MissionState::kTeleop: return "teleop";
    case MissionState::kPause: return "pause";
    case MissionState::kRelease: return "release";
    case MissionState::kReleased: return "released";
    case MissionState::kExit: return "exit";
    case MissionState::kSafeHold: return "safe_hold";
    case MissionState::kStopped: return "stopped";
    case MissionState::kCount: break;
  }
  return "unknown";
}

const char* to_string(OperatorEvent e) noexcept {
  switch (e) {
    case OperatorEvent::kNone: return "none";
    case OperatorEvent::kKick: return "kick";
    case OperatorEvent::kHandsTogether: return "hands_together";
    case OperatorEvent::kHandsApart: return "hands_apart";
    case OperatorEvent::kCount: break;
  }
  return "unknown";
}

const char* to_string(BreakCause c) noexcept {
  switch (c) {
    case BreakCause::kNone: return "none";
    case BreakCause::kObjectNotFound: return "object_not_found";
    case BreakCause::kGraspFailed: return "grasp_failed";
    case BreakCause::kSlip: return "slip";
    case BreakCause::kCrush: return "crush";
    case BreakCause::kContactLost: return "contact_lost";
    case BreakCause::kSensorFault: return "sensor_fault";
    case BreakCause::kForceRegulation: return "force_regulation";
    case BreakCause::kRobotLinkLost: return "robot_link_lost";
    case BreakCause::kTargetNotReached: return "target_not_reached";
    case BreakCause::kControlFault: return "control_fault";
    case BreakCause::kRobotMeasurementInvalid: return "robot_measurement_invalid";
    case BreakCause::kCount: break;
  }
  return "unknown";
}

const char* to_string(Reaction r) noexcept {
  switch (r) {
    case Reaction::kNone: return "none";
    case Reaction::kHoldPosition: return "hold_position";
    case Reaction::kHoldKeepSqueeze: return "hold_keep_squeeze";
    case Reaction::kEaseSqueeze: return "ease_squeeze";
    case Reaction::kStop: return "stop";
    case Reaction::kCount: break;
  }
  return "unknown";
}

MissionState Supervisor::on_event(MissionState s, OperatorEvent e) noexcept {
  using S = MissionState;
  using E = OperatorEvent;
  switch (s) {
    case S::kReady:
      if (e == E::kKick) return S::kTeleop;
      if (e == E::kHandsApart) return S::kRelease;
      break;
    case S::kTeleop:
      if (e == E::kHandsTogether) return S::kPause;
      if (e == E::kHandsApart) return S::kHome;
      break;
    case S::kPause:
      if (e == E::kKick) return S::kTeleop;
      if (e == E::kHandsApart) return S::kHome;
      break;
    case S::kReleased:
      if (e == E::kKick) return S::kExit;
      break;
    default: break;
  }
  return s;
}

Reaction Supervisor::reaction_of(BreakCause c) noexcept {
  switch (c) {
    case BreakCause::kNone: return Reaction::kNone;
    case BreakCause::kObjectNotFound: return Reaction::kHoldPosition;  // nothing held: stay clear
    case BreakCause::kGraspFailed: return Reaction::kHoldPosition;
    case BreakCause::kSlip: return Reaction::kHoldKeepSqueeze;  // stop moving, keep holding
    case BreakCause::kCrush: return Reaction::kEaseSqueeze;     // stop moving, squeeze less
    case BreakCause::kContactLost: return Reaction::kHoldPosition;
    case BreakCause::kSensorFault: return Reaction::kHoldPosition;  // no force feedback: hold poses
    case BreakCause::kForceRegulation: return Reaction::kHoldPosition;
    case BreakCause::kRobotLinkLost: return Reaction::kStop;  // nothing can be commanded
    case BreakCause::kTargetNotReached: return Reaction::kHoldKeepSqueeze;
    case BreakCause::kControlFault: return Reaction::kStop;
    case BreakCause::kRobotMeasurementInvalid: return Reaction::kStop;  // the robot's state is unknown
    case BreakCause::kCount: break;
  }
  return Reaction::kStop;
}

void Supervisor::enter(MissionState s, double t_s, SupervisorOutput& out) noexcept {
  out.previous = state_;
  out.changed = true;
  state_ = s;
  entered_s_ = t_s;
  ++transitions_;
}

SupervisorOutput Supervisor::step(const SupervisorInput& in) noexcept {
  using S = MissionState;
  SupervisorOutput out;
  if (!started_) {
    started_ = true;
    entered_s_ = in.t_s;
    last_t_s_ = in.t_s;
  }
  const double dt = in.t_s > last_t_s_ ? in.t_s - last_t_s_ : 0.0;
  last_t_s_ = in.t_s;
  time_in_state_[static_cast<std::size_t>(state_)] += dt;
  out.previous = state_;

  const bool terminal = state_ == S::kExit || state_ == S::kStopped || state_ == S::kSafeHold;
  // 1. Loop breaks. What holds an object matters for slip and crush; the link and sensors always.
  if (!terminal) {
    const bool holding = state_ != S::kLocate && state_ != S::kReleased;
    BreakCause c = BreakCause::kNone;
    if (in.robot_link_lost) c = BreakCause::kRobotLinkLost;
    else if (in.robot_measurement_invalid) c = BreakCause::kRobotMeasurementInvalid;
    else if (in.control_fault) c = BreakCause::kControlFault;
    else if (in.sensor_fault) c = BreakCause::kSensorFault;
    else if (holding && state_ != S::kApproach && state_ != S::kRelease && in.crush) c = BreakCause::kCrush;
    // Contact lost before slip: a pad that touches nothing must not keep the squeeze law (the slip
    // reaction), which would close it on air (found by the whole scenario: an object taken away
    // while held trips both rules in the same cycle).
    else if (holding && state_ != S::kApproach && state_ != S::kRelease && in.contact_lost)
      c = BreakCause::kContactLost;
    else if (holding && state_ != S::kApproach && state_ != S::kRelease && in.slip) c = BreakCause::kSlip;
    else if (holding && state_ != S::kApproach && state_ != S::kRelease && in.force_regulation)
      c = BreakCause::kForceRegulation;
    // 2. Timeouts of the states that move on their own.
    else if (state_ == S::kLocate && in.t_s - entered_s_ > params_.locate_timeout_s && !in.aligned)
      c = BreakCause::kObjectNotFound;
    else if (state_ == S::kApproach && !in.in_contact &&
             (in.approach_exhausted || in.t_s - entered_s_ > params_.approach_timeout_s))
      c = BreakCause::kGraspFailed;
    else if ((state_ == S::kLift || state_ == S::kHome || state_ == S::kRelease || state_ == S::kSqueeze) &&
             in.t_s - entered_s_ > params_.motion_timeout_s)
      c = BreakCause::kTargetNotReached;
    if (c != BreakCause::kNone) {
      cause_ = c;
      reaction_ = reaction_of(c);
      enter(reaction_ == Reaction::kStop ? S::kStopped : S::kSafeHold, in.t_s, out);
    }
  }
  // 3. The state's own transition.
  if (!out.changed && !terminal) {
    S next = state_;
    switch (state_) {
      case S::kLocate:
        if (in.aligned) next = S::kApproach;
        break;
      case S::kApproach:
        if (in.in_contact) next = S::kSqueeze;
        break;
      case S::kSqueeze:
        if (in.squeeze_settled) next = S::kLift;
        break;
      case S::kLift:
        if (in.lifted) next = S::kHome;
        break;
      case S::kHome:
        if (in.at_target) next = S::kReady;
        break;
      case S::kRelease:
        if (in.at_target) next = S::kReleased;
        break;
      case S::kTeleop:
        // Tracking lost: hold where the object is (pause), never release.
        if (!in.operator_tracked) next = S::kPause;
        break;
      default: break;
    }
    if (next == state_ && in.event != OperatorEvent::kNone) {
      next = on_event(state_, in.event);
      // Teleoperation needs a tracked operator to start or resume.
      if (next == S::kTeleop && !in.operator_tracked) next = state_;
      if (next != state_) out.accepted = in.event;
      else ++ignored_events_;
    }
    if (next != state_) enter(next, in.t_s, out);
  }
  out.state = state_;
  out.cause = cause_;
  out.reaction = reaction_;
  return out;
}

}  // namespace dualarm::control
