#include <dualarm/firmware/grasp_cycle.hpp>

#include <cmath>
#include <limits>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::LinkStatus;
using control::Status;
using control::Transform;
using control::Vector12d;
using control::Vector3d;

const char* to_string(GraspPhase p) noexcept {
  switch (p) {
    case GraspPhase::kHold: return "hold";
    case GraspPhase::kApproach: return "approach";
    case GraspPhase::kGrasp: return "grasp";
    case GraspPhase::kRelease: return "release";
  }
  return "unknown";
}

namespace {

void put_pose(std::array<double, 7>& out, const Transform& X) noexcept {
  Eigen::Quaterniond q(X.R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  out = {X.p.x(), X.p.y(), X.p.z(), q.w(), q.x(), q.y(), q.z()};
}

}  // namespace

GraspCycle::GraspCycle(CycleCore& core, control::FtSource& ft, const GraspCycleOptions& options)
    : core_(core),
      ft_(ft),
      options_(options),
      controller_(core.model(), options.cycle.control),
      load_(options.load),
      monitor_(options.monitor) {
  if (auto e = control::validate(options.squeeze)) throw std::invalid_argument(e->field + ": " + e->message);
}

void GraspCycle::start() noexcept {
  core_.update_commanded_kinematics();
  X_hold_ = core_.commanded_kinematics().X_BT;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    (void)ft_.read(arm, ft_meas_[a]);
    ft_last_fresh_ns_[a] = ft_meas_[a].t_ns;
  }
  const control::KinematicsData& kin = core_.kinematics();
  prev_separation_m_ = (kin.X_BT[1].p - kin.X_BT[0].p).norm();
  last_robot_sequence_ = core_.measurement().sequence;
  phase_ = GraspPhase::kHold;
}

void GraspCycle::start_approach(const Transform& X_BO_at_grasp) noexcept {
  const control::KinematicsData& kin_ = core_.kinematics();
  X_BO_grasp_ = X_BO_at_grasp;
  X_hold_ = kin_.X_BT;
  in_contact_ = {false, false};
  exhausted_ = {false, false};
  for (std::size_t a = 0; a < control::kNumArms; ++a) p_approach_start_[a] = kin_.X_BT[a].p;
  phase_ = GraspPhase::kApproach;
}

void GraspCycle::hold_here() noexcept {
  X_hold_ = core_.kinematics().X_BT;
  phase_ = GraspPhase::kHold;
}

void GraspCycle::start_release(double distance_m) noexcept {
  const control::KinematicsData& kin_ = core_.kinematics();
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    X_release_[a] = kin_.X_BT[a];
    X_release_[a].p -= distance_m * kin_.X_BT[a].R.col(2);  // away from the object
  }
  lifted_ = false;
  load_.set_lifted(false);
  phase_ = GraspPhase::kRelease;
}

void GraspCycle::set_lifted(bool lifted) noexcept {
  lifted_ = lifted;
  load_.set_lifted(lifted);
}

GraspCycleResult GraspCycle::step(const CycleClock& clock, bool log_compute_time) noexcept {
  GraspCycleResult res;
  const double dt = options_.cycle.control.period_s;

  // 1. Joint angles (the core's link rules).
  res.base.read_status = core_.begin();

  // 2. Kinematics at the measured and the commanded configuration.
  core_.update_kinematics();
  const control::JointMeasurement& meas_ = core_.measurement();
  const control::KinematicsData& kin_ = core_.kinematics();
  const control::KinematicsData& kin_cmd_ = core_.commanded_kinematics();
  const control::Vector15d& q_cmd_ = core_.q_cmd();

  // 3. Both F/T sensors -> forces of the pads on the object, in B.
  std::array<Vector3d, control::kNumArms> F_B;
  std::array<double, control::kNumArms> age_s{};
  std::array<bool, control::kNumArms> saturated{};
  const double t_now_s = static_cast<double>(meas_.t_ns) * 1e-9;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    if (ft_.read(arm, ft_meas_[a]) == LinkStatus::kOk) ft_last_fresh_ns_[a] = ft_meas_[a].t_ns;
    const control::Matrix3d R_BS = kin_.X_BF[a].R * options_.X_FS[a].R;
    F_B[a] = control::pad_force_on_object_B(ft_meas_[a], R_BS, options_.tools[a], options_.g_B);
    age_s[a] = t_now_s - static_cast<double>(ft_last_fresh_ns_[a]) * 1e-9;
    saturated[a] = ft_meas_[a].saturated;
  }
  const Vector3d h_g = options_.g_B.normalized();
  const Vector3d h_LR = control::squeeze_axis(kin_.X_BT);
  if (lifted_) load_.update(F_B[0], F_B[1], h_g, dt);
  res.setpoints = control::squeeze_setpoints(options_.squeeze, h_LR, h_g,
                                             options_.load_compensation ? load_.weight_n() : 0.0);

  // 4. The law of the phase.
  control::Vector15d dq = control::Vector15d::Zero();
  if (core_.ok()) {
    const Vector12d& K = controller_.gains();
    const Vector12d& e_max = controller_.error_limits();
    Vector12d rhs = Vector12d::Zero();
    Status st = Status::kOk;
    if (phase_ == GraspPhase::kHold || phase_ == GraspPhase::kRelease) {
      control::TaskTarget target;
      target.X_BT = phase_ == GraspPhase::kHold ? X_hold_ : X_release_;
      st = controller_.step(kin_, q_cmd_, kin_cmd_, target, out_);
      if (phase_ == GraspPhase::kRelease)
        res.release_error_m = std::max((kin_.X_BT[0].p - X_release_[0].p).norm(),
                                       (kin_.X_BT[1].p - X_release_[1].p).norm());
    } else {
      Vector12d e = Vector12d::Zero();
      Vector12d v = Vector12d::Zero();  // desired task velocity added to -K e
      std::array<Vector3d, control::kNumArms> eps_arm;
      std::array<double, control::kNumArms> eta_arm{};
      if (phase_ == GraspPhase::kApproach) {
        for (Arm arm : kArms) {
          const auto a = static_cast<std::size_t>(control::arm_index(arm));
          const int r = control::task_row(arm);
          const Vector3d n = kin_.X_BT[a].R.col(2);  // pad normal, into the object
          const double f_n = F_B[a].dot(n);
          if (f_n >= options_.contact_force_n && !in_contact_[a]) {
            in_contact_[a] = true;
            X_hold_[a].p = kin_.X_BT[a].p;  // stop where contact was made
          }
          if (!in_contact_[a] && !exhausted_[a] &&
              n.dot(kin_.X_BT[a].p - p_approach_start_[a]) >= options_.approach_travel_max_m) {
            exhausted_[a] = true;
            X_hold_[a].p = kin_.X_BT[a].p;  // nothing there: stop, do not close on air
          }
          control::vector_quaternion(kin_.X_BT[a].R * X_hold_[a].R.transpose(), eps_arm[a], eta_arm[a]);
          e.segment<3>(r) = eps_arm[a];
          Vector3d e_p = kin_.X_BT[a].p - X_hold_[a].p;
          if (!in_contact_[a] && !exhausted_[a]) {
            e_p -= n * n.dot(e_p);  // free along the normal: constant-velocity approach
            v.segment<3>(r + 3) = options_.approach_speed_m_s * n;
          }
          e.segment<3>(r + 3) = e_p;
        }
        if (in_contact_[0] && in_contact_[1]) {
          offsets_ = control::capture_grasp(kin_.X_BT[0], kin_.X_BT[1], X_BO_grasp_);
          X_BO_d_ = control::estimate_object_pose(kin_.X_BT, offsets_);
          monitor_.reset();
          phase_ = GraspPhase::kGrasp;
        }
      } else {  // kGrasp: eq. 14
        // Eq. 10 saturated on the object error and mapped rigidly (see rigid_object_task_rhs),
        // plus the eq. 13 correction and the eq. 6 squeeze velocities.
        X_BO_hat_ = control::estimate_object_pose(kin_.X_BT, offsets_);
        control::Vector6d e_max_O;
        e_max_O << e_max.head<3>(), e_max.segment<3>(3);
        // The error from the measured tools, the rigid map (lever arms here, the Jacobian below)
        // at the commanded configuration, where the robot will execute this increment.
        const control::Transform X_BO_cmd = control::estimate_object_pose(kin_cmd_.X_BT, offsets_);
        const control::ObjectTaskRhs task = control::rigid_object_task_rhs(X_BO_hat_, X_BO_d_, kin_cmd_.X_BT,
                                                                           X_BO_cmd.p, K[0], K[3], e_max_O);
        e = task.error;
        const Vector12d e_c = control::correction_error(kin_.X_BT, offsets_, X_BO_hat_, h_LR);
        res.squeeze = control::squeeze_velocities(options_.squeeze, res.setpoints, F_B[0], F_B[1], h_LR);
        grasp_rhs_ = task.rhs + options_.correction_gain_1_s * e_c - control::squeeze_task_velocity(res.squeeze);
        eps_arm = {task.sigma, task.sigma};
        eta_arm = {task.eta, task.eta};
        res.object_position_error_m = (X_BO_hat_.p - X_BO_d_.p).norm();
        res.object_rotation_error_rad = control::rotation_angle_between(X_BO_hat_.R, X_BO_d_.R);
      }
      // Rotation rows of e, e_c and v are in sigma space (the correction's rotation error is a vector
      // quaternion too; the squeeze has none), so one V serves the whole right-hand side. Holding
      // the object, the Jacobian is the commanded configuration's (rigid_object_task_rhs says why).
      const control::Matrix12x15d& J = phase_ == GraspPhase::kGrasp ? kin_cmd_.J : kin_.J;
      control::Matrix12x15d Ja = J;
      for (Arm arm : kArms) {
        const auto a = static_cast<std::size_t>(control::arm_index(arm));
        const int r = control::task_row(arm);
        Ja.block<3, control::kNumJoints>(r, 0) = control::vector_quaternion_jacobian(eps_arm[a], eta_arm[a]) *
                                                 J.block<3, control::kNumJoints>(r, 0);
      }
      rhs = phase_ == GraspPhase::kGrasp ? grasp_rhs_
                                         : Vector12d(K.cwiseProduct(e.cwiseMax(-e_max).cwiseMin(e_max)) - v);
      out_.error = e;
      st = controller_.solve(kin_, q_cmd_, kin_cmd_, Ja, rhs, out_, phase_ == GraspPhase::kGrasp);
    }
    if (st == Status::kOk) {
      dq = out_.dq_rad;
    } else {
      res.base.control_status = st;
      core_.latch(CycleFault::kControl);
    }
  }

  // 5. Monitors (every cycle; they only latch).
  const double separation = (kin_.X_BT[1].p - kin_.X_BT[0].p).norm();
  control::GraspMonitorInput mi;
  mi.t_s = clock.t_s;
  mi.F_L_B = F_B[0];
  mi.F_R_B = F_B[1];
  mi.n_L_B = kin_.X_BT[0].R.col(2);
  mi.n_R_B = kin_.X_BT[1].R.col(2);
  mi.h_LR_B = h_LR;
  mi.h_g_B = h_g;
  mi.f_L_setpoint_n = res.setpoints.f_L_n;
  mi.f_R_setpoint_n = res.setpoints.f_R_n;
  mi.weight_estimate_n = load_.latched() ? load_.weight_n() : 0.0;
  mi.lifted = lifted_;  // the support rules need no latched weight (slip (e) makes its own reference)
  mi.p_object_B = phase_ == GraspPhase::kGrasp ? X_BO_hat_.p : Vector3d(0.5 * (kin_.X_BT[0].p + kin_.X_BT[1].p));
  // The measurement's time on the robot's clock (its sequence counts robot periods), not its
  // receive time: a state delayed or reordered on the wire still carries the right time.
  robot_ticks_ += static_cast<std::uint32_t>(meas_.sequence - last_robot_sequence_);
  last_robot_sequence_ = meas_.sequence;
  mi.p_object_t_s = static_cast<double>(robot_ticks_) * options_.cycle.control.period_s;
  mi.pad_separation_m = separation;
  mi.pad_closing_speed_m_s = (separation - prev_separation_m_) / dt;
  mi.ft_saturated = saturated;
  mi.ft_sample_age_s = age_s;
  mi.squeezing = phase_ == GraspPhase::kGrasp;
  monitor_.update(mi);
  prev_separation_m_ = separation;
  res.grasp_fault = monitor_.faults().any();

  // 6. Command (NaN never reaches the robot: the core's guard).
  res.base.write_status = core_.command(dq);
  res.base.fault = core_.fault();
  res.phase = phase_;
  res.in_contact = in_contact_;
  res.approach_exhausted = phase_ == GraspPhase::kApproach && (exhausted_[0] || exhausted_[1]);
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    res.base.pos_err_m[a] = out_.error.segment<3>(control::task_row(arm) + 3).norm();
    res.base.rot_err_rad[a] = 2.0 * std::asin(std::min(1.0, out_.error.segment<3>(control::task_row(arm)).norm()));
  }
  ++cycles_;

  // 7. Telemetry.
  const std::int64_t compute_ns = core_.end_compute();
  if (core_.logging()) {
    TelemetryRow& row_ = core_.row();
    std::uint32_t flags = core_.flags();
    if (!core_.ok()) flags |= kFlagFault;
    fill_motion_row(
        row_, cycles_ - 1, clock, res.base, meas_, core_.q_cmd(), dq, out_, flags,
        log_compute_time ? static_cast<double>(compute_ns) * 1e-3 : std::numeric_limits<double>::quiet_NaN());
    row_.grasp_phase = static_cast<std::uint8_t>(phase_);
    std::uint32_t bits = 0;
    for (std::size_t i = 0; i < control::kNumGraspFaults; ++i)
      if (monitor_.faults().active[i]) bits |= 1u << i;
    row_.grasp_faults = bits;
    for (int i = 0; i < 3; ++i) {
      row_.F_L_B[static_cast<std::size_t>(i)] = F_B[0][i];
      row_.F_R_B[static_cast<std::size_t>(i)] = F_B[1][i];
    }
    row_.squeeze_n = {res.squeeze.f_L_n, res.squeeze.f_R_n};
    row_.squeeze_setpoint_n = {res.setpoints.f_L_n, res.setpoints.f_R_n};
    row_.weight_estimate_n = load_.weight_n();
    put_pose(row_.X_BO_hat, X_BO_hat_);
    put_pose(row_.X_BO_true, X_BO_true_);
    if (annotated_) {
      row_.cycle = ann_cycle_;
      row_.sup_state = ann_state_;
      put_pose(row_.X_BO_cmd, ann_X_cmd_);
    }
    core_.push_row();
  }
  return res;
}

}  // namespace dualarm::firmware
