#include <dualarm/control/task_control.hpp>

#include <dualarm/control/grasp.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dualarm::control {
std::optional<ConfigError> validate(const TaskControlParams& p, const DualArmModel& model) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(p.period_s)) return ConfigError{"control.period_s", "must be positive"};
  if (!positive(p.gain_rotation_1_s)) return ConfigError{"control.gain_rotation_1_s", "must be positive"};
  if (!positive(p.gain_position_1_s)) return ConfigError{"control.gain_position_1_s", "must be positive"};
  if (!positive(p.error_max_rotation) || p.error_max_rotation > 1.0)
    return ConfigError{"control.error_max_rotation", "must be in (0, 1] (a vector-quaternion component)"};
  if (!positive(p.error_max_position_m)) return ConfigError{"control.error_max_position_m", "must be positive"};
  if (!nonneg(p.damping_max)) return ConfigError{"control.damping_max", "must be non-negative"};
  if (!positive(p.singular_threshold)) return ConfigError{"control.singular_threshold", "must be positive"};
  if (!positive(p.joint_velocity_limit_rad_s))
    return ConfigError{"control.joint_velocity_limit_rad_s", "must be positive"};
  if (p.joint_velocity_limit_rad_s > model.velocity_max_rad_s().maxCoeff())
    return ConfigError{"control.joint_velocity_limit_rad_s", "exceeds every joint's own velocity limit (max " +
                                                                 std::to_string(model.velocity_max_rad_s().maxCoeff()) +
                                                                 " rad/s)"};
  if (!nonneg(p.joint_limit_margin_rad)) return ConfigError{"control.joint_limit_margin_rad", "must be non-negative"};
  if (!nonneg(p.gamma_q_1_s)) return ConfigError{"control.gamma_q_1_s", "must be non-negative"};
  if (!nonneg(p.gamma_p_1_s)) return ConfigError{"control.gamma_p_1_s", "must be non-negative"};
  if (p.closed_chain_limits != ClosedChainLimits::kNullSpace && p.closed_chain_limits != ClosedChainLimits::kCoupled)
    return ConfigError{"control.closed_chain_limits", "must be null_space or coupled"};
  if (p.num_walls < 0 || p.num_walls > kMaxWalls)
    return ConfigError{"control.walls", "at most " + std::to_string(kMaxWalls) + " walls"};
  for (int w = 0; w < p.num_walls; ++w) {
    const auto& wall = p.walls[static_cast<std::size_t>(w)];
    const std::string f = "control.walls[" + std::to_string(w) + "]";
    if (!wall.c_B.allFinite()) return ConfigError{f + ".point", "must be finite"};
    if (!wall.n_B.allFinite() || std::abs(wall.n_B.norm() - 1.0) > 1e-6)
      return ConfigError{f + ".normal", "must be a unit vector"};
    if (!nonneg(wall.margin_m)) return ConfigError{f + ".margin_m", "must be non-negative"};
  }
  return std::nullopt;
}

double rotation_angle_between(const Matrix3d& R_a, const Matrix3d& R_b) noexcept {
  const double c = std::clamp(0.5 * ((R_a * R_b.transpose()).trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}

void vector_quaternion(const Matrix3d& R, Vector3d& eps, double& eta) noexcept {
  Eigen::Quaterniond quat(R);
  if (quat.w() < 0.0) quat.coeffs() = -quat.coeffs();
  quat.normalize();
  eps = quat.vec();
  eta = quat.w();
}

Matrix3d vector_quaternion_jacobian(const Vector3d& eps, double eta) noexcept {
  return 0.5 * (eta * Matrix3d::Identity() - skew(eps));
}

double joint_limit_potential(const DualArmModel& model, double margin_rad, const Vector15d& q,
                             Vector15d& gradient) noexcept {
  double rho = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double lo = model.lower_rad()[i] + margin_rad;
    const double hi = model.upper_rad()[i] - margin_rad;
    double d = 0.0;
    if (q[i] > hi) d = q[i] - hi;
    else if (q[i] < lo) d = q[i] - lo;
    gradient[i] = d;
    rho += 0.5 * d * d;
  }
  return rho;
}

TaskSpaceController::TaskSpaceController(const DualArmModel& model, const TaskControlParams& params)
    : model_(model), params_(params) {
  if (auto e = validate(params, model)) throw std::invalid_argument(e->field + ": " + e->message);
  for (Arm arm : kArms) {
    const int r = task_row(arm);
    gain_.segment<3>(r).setConstant(params.gain_rotation_1_s);
    gain_.segment<3>(r + 3).setConstant(params.gain_position_1_s);
    error_max_.segment<3>(r).setConstant(params.error_max_rotation);
    error_max_.segment<3>(r + 3).setConstant(params.error_max_position_m);
  }
  joint_velocity_limit_ = model.velocity_max_rad_s().cwiseMin(Vector15d::Constant(params.joint_velocity_limit_rad_s));
  Ja_.setZero();
  A_.setIdentity();
  v_min_.setConstant(1.0 / std::sqrt(double{kTaskDim}));
}

Status TaskSpaceController::step(const KinematicsData& kin, const Vector15d& q_cmd, const KinematicsData& kin_cmd,
                                 const TaskTarget& target, TaskControlOutput& out) noexcept {
  out.dq_rad.setZero();
  out.qdot_rad_s.setZero();
  out.position_limited = false;
  out.wall_limited = false;
  out.velocity_scale = 1.0;
  if (!q_cmd.allFinite() || !kin.J.allFinite()) return Status::kNonFiniteInput;

  // Errors (eq. 2 layout) and the representation Jacobian V.
  Ja_ = kin.J;
  Vector12d e;
  Vector12d rhs;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const int r = task_row(arm);
    const Transform& X = kin.X_BT[a];
    const Transform& Xd = target.X_BT[a];
    if (!Xd.R.allFinite() || !Xd.p.allFinite()) return Status::kNonFiniteInput;
    Vector3d eps;
    double eta = 1.0;
    vector_quaternion(X.R * Xd.R.transpose(), eps, eta);
    e.segment<3>(r) = eps;
    e.segment<3>(r + 3) = X.p - Xd.p;
    Ja_.block<3, kNumJoints>(r, 0) = vector_quaternion_jacobian(eps, eta) * kin.J.block<3, kNumJoints>(r, 0);
  }
  out.error = e;
  rhs = gain_.cwiseProduct(e.cwiseMax(-error_max_).cwiseMin(error_max_));
  return solve(kin, q_cmd, kin_cmd, Ja_, rhs, out);
}

Status TaskSpaceController::solve(const KinematicsData& kin, const Vector15d& q_cmd, const KinematicsData& kin_cmd,
                                  const Matrix12x15d& Ja, const Vector12d& rhs_in, TaskControlOutput& out,
                                  bool closed_chain) noexcept {
  out.dq_rad.setZero();
  out.qdot_rad_s.setZero();
  out.position_limited = false;
  out.wall_limited = false;
  out.velocity_scale = 1.0;
  if (!q_cmd.allFinite() || !kin.J.allFinite() || !Ja.allFinite() || !rhs_in.allFinite())
    return Status::kNonFiniteInput;
  if (&Ja != &Ja_) Ja_ = Ja;
  Vector12d rhs = rhs_in;

  // Wall potentials (task space), at the commanded tool points.
  for (int w = 0; w < params_.num_walls; ++w) {
    const VirtualWall& wall = params_.walls[static_cast<std::size_t>(w)];
    for (Arm arm : kArms) {
      if ((arm == Arm::kLeft && !wall.left) || (arm == Arm::kRight && !wall.right)) continue;
      const auto a = static_cast<std::size_t>(arm_index(arm));
      const double s = (kin_cmd.X_BT[a].p - wall.c_B).dot(wall.n_B) + wall.margin_m;
      if (s > 0.0) rhs.segment<3>(task_row(arm) + 3) += params_.gamma_p_1_s * s * wall.n_B;
    }
  }

  // Smallest singular value of J_a by inverse iteration on A = J_a J_a^T (warm-started), then the
  // adaptive damping and the damped least-squares solve (eq. 3).
  A_.noalias() = Ja_ * Ja_.transpose();
  ldlt_.compute(A_ + 1e-12 * Matrix12d::Identity());
  if (ldlt_.info() != Eigen::Success) return Status::kFactorization;
  double lambda_min = 0.0;
  for (int it = 0; it < 4; ++it) {
    Vector12d w = ldlt_.solve(v_min_);
    const double n = w.norm();
    if (!(n > 0.0) || !std::isfinite(n)) break;
    v_min_ = w / n;
  }
  lambda_min = std::max(0.0, v_min_.dot(A_ * v_min_));
  if (!v_min_.allFinite()) v_min_.setConstant(1.0 / std::sqrt(double{kTaskDim}));
  const double s_min = std::sqrt(lambda_min);
  const double s0 = params_.singular_threshold;
  const double beta = s_min < s0 ? params_.damping_max * (1.0 - (s_min / s0) * (s_min / s0)) : 0.0;
  out.sigma_min = s_min;
  out.damping = beta;

  llt_.compute(A_ + (beta + 1e-9) * Matrix12d::Identity());
  if (llt_.info() != Eigen::Success) return Status::kFactorization;
  Vector15d qdot = -(Ja_.transpose() * llt_.solve(rhs));

  // Joint-limit potential at the commanded configuration.
  Vector15d grad;
  if (joint_limit_potential(model_, params_.joint_limit_margin_rad, q_cmd, grad) > 0.0) {
    // Holding an object the two arms form a closed chain: the repulsion must not pull the tools
    // apart. Either it stays in the task's null space (llt_ holds eq. 3's damped J_a J_a^T), or
    // eq. 11 carries one arm's repulsion across the grasp so both tools move as one body.
    if (closed_chain) {
      if (params_.closed_chain_limits == ClosedChainLimits::kCoupled)
        grad = coupled_joint_potential(grad, kin_cmd.J, kin_cmd.X_BT);
      else grad -= Ja_.transpose() * llt_.solve(Ja_ * grad);
    }
    qdot -= params_.gamma_q_1_s * grad;
  }
  out.qdot_rad_s = qdot;

  // Joint velocity limit: uniform scaling keeps the direction of motion.
  double scale = 1.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double ratio = std::abs(qdot[i]) / joint_velocity_limit_[i];
    if (ratio > 1.0 / scale) scale = 1.0 / ratio;
  }
  out.velocity_scale = scale;
  Vector15d dq = qdot * (scale * params_.period_s);

  // Hard walls on the commanded tool points, in two passes. (1) Project out the part of dq that
  // would carry a point past the wall; a point already past it (by first-order error) is pulled
  // back by at most kWallPullback_m per cycle. (2) After the per-joint box below, scale the whole
  // dq down if the box clip put motion into a wall back: scaling toward zero keeps the box.
  constexpr double kWallPullback_m = 1e-4;
  auto wall_slack = [&](const VirtualWall& wall, Arm arm, Vector15d& g) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    g = kin_cmd.J.block<3, kNumJoints>(task_row(arm) + 3, 0).transpose() * wall.n_B;
    return (kin_cmd.X_BT[a].p - wall.c_B).dot(wall.n_B);  // s_now
  };
  auto applies = [](const VirtualWall& wall, Arm arm) { return arm == Arm::kLeft ? wall.left : wall.right; };
  for (int w = 0; w < params_.num_walls; ++w) {
    const VirtualWall& wall = params_.walls[static_cast<std::size_t>(w)];
    for (Arm arm : kArms) {
      if (!applies(wall, arm)) continue;
      Vector15d g;
      const double s_now = wall_slack(wall, arm, g);
      const double allowed = s_now > 0.0 ? std::max(0.0, s_now - kWallPullback_m) : 0.0;
      const double excess = s_now + g.dot(dq) - allowed;
      const double gg = g.squaredNorm();
      if (excess > 0.0 && gg > 1e-12) {
        dq -= g * (excess / gg);
        out.wall_limited = true;
      }
    }
  }

  // Per-joint box: velocity limit and position limits on the commanded configuration. When q_cmd
  // is already outside its limits, the only motion allowed is back toward them.
  for (int i = 0; i < kNumJoints; ++i) {
    const double vdt = joint_velocity_limit_[i] * params_.period_s;
    const double lo_room = model_.lower_rad()[i] - q_cmd[i];
    const double hi_room = model_.upper_rad()[i] - q_cmd[i];
    double lo = std::max(-vdt, lo_room);
    double hi = std::min(vdt, hi_room);
    if (lo > hi) {  // outside the limits
      lo = hi = (lo_room > 0.0) ? std::min(vdt, lo_room) : std::max(-vdt, hi_room);
    }
    const double clipped = std::clamp(dq[i], lo, hi);
    const bool by_position = (clipped == lo && lo == lo_room) || (clipped == hi && hi == hi_room) || lo_room > 0.0 ||
                             hi_room < 0.0;
    if (clipped != dq[i] && by_position) out.position_limited = true;
    dq[i] = clipped;
  }

  // Pass (2) of the walls: no joint-box clip may put motion into a wall back.
  double wall_scale = 1.0;
  for (int w = 0; w < params_.num_walls; ++w) {
    const VirtualWall& wall = params_.walls[static_cast<std::size_t>(w)];
    for (Arm arm : kArms) {
      if (!applies(wall, arm)) continue;
      Vector15d g;
      const double s_now = wall_slack(wall, arm, g);
      const double into = g.dot(dq);
      const double room = std::max(0.0, -s_now);  // how far the point may still go
      if (into > room) wall_scale = std::min(wall_scale, room / into);
    }
  }
  if (wall_scale < 1.0) {
    dq *= wall_scale;
    out.wall_limited = true;
  }

  if (!dq.allFinite()) return Status::kNonFiniteOutput;
  out.dq_rad = dq;
  return Status::kOk;
}

}  // namespace dualarm::control
