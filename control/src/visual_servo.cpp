#include <dualarm/control/visual_servo.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dualarm::control {

namespace {

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }
bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

std::optional<ConfigError> validate(const VisualServoParams& p) {
  if (!finite_pos(p.standoff_m)) return ConfigError{"servo.standoff_m", "must be positive"};
  if (!finite_nonneg(p.object_min_m)) return ConfigError{"servo.object_min_m", "must be >= 0"};
  if (!finite_nonneg(p.object_margin_m)) return ConfigError{"servo.object_margin_m", "must be >= 0"};
  if (p.object_min_m + p.object_margin_m >= p.standoff_m)
    return ConfigError{"servo.object_min_m",
                       "object_min_m + object_margin_m must stay below standoff_m "
                       "(else the object potential fights the alignment)"};
  if (!finite_nonneg(p.gamma_object_1_s)) return ConfigError{"servo.gamma_object_1_s", "must be >= 0"};
  if (!p.body_axis_B.allFinite()) return ConfigError{"servo.body_axis_B", "must be finite"};
  if (!finite_nonneg(p.body_radius_m)) return ConfigError{"servo.body_radius_m", "must be >= 0"};
  if (!finite_nonneg(p.body_margin_m)) return ConfigError{"servo.body_margin_m", "must be >= 0"};
  if (!finite_nonneg(p.gamma_body_1_s)) return ConfigError{"servo.gamma_body_1_s", "must be >= 0"};
  if (!finite_nonneg(p.fov_inset_rad)) return ConfigError{"servo.fov_inset_rad", "must be >= 0"};
  if (!finite_nonneg(p.fov_band_rad)) return ConfigError{"servo.fov_band_rad", "must be >= 0"};
  if (!finite_nonneg(p.gamma_fov_1_s)) return ConfigError{"servo.gamma_fov_1_s", "must be >= 0"};
  return std::nullopt;
}

TaskTarget desired_tool_poses(const Transform& X_BO, const ServoObject& object, double standoff_m) noexcept {
  TaskTarget t;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const ServoContact& c = object.contacts[a];
    const Vector3d n = (X_BO.R * c.n_O).normalized();
    const Vector3d z = -n;
    Vector3d x = X_BO.R * object.x_hint_O[a];
    x -= x.dot(z) * z;
    if (x.norm() < 1e-6) {  // hint along the normal: any perpendicular axis
      x = z.unitOrthogonal();
    }
    x.normalize();
    const Vector3d y = z.cross(x);
    t.X_BT[a].R.col(0) = x;
    t.X_BT[a].R.col(1) = y;
    t.X_BT[a].R.col(2) = z;
    t.X_BT[a].p = X_BO * c.p_O + standoff_m * n;
  }
  return t;
}

Vector3d object_wall_velocity(const Vector3d& p_BT, const Vector3d& p_BC, const Vector3d& n_B,
                              const VisualServoParams& params) noexcept {
  const double d = (p_BT - p_BC).dot(n_B);
  const double s = params.object_min_m + params.object_margin_m - d;
  if (!(s > 0.0)) return Vector3d::Zero();
  return params.gamma_object_1_s * s * n_B;
}

Vector3d body_wall_velocity(const Vector3d& p_B, const VisualServoParams& params) noexcept {
  Vector3d r = p_B - params.body_axis_B;
  r.z() = 0.0;
  const double dist = r.norm();
  const double s = params.body_radius_m + params.body_margin_m - dist;
  if (!(s > 0.0)) return Vector3d::Zero();
  const Vector3d dir = dist > 1e-9 ? Vector3d(r / dist) : Vector3d(Vector3d::UnitX());
  return params.gamma_body_1_s * s * dir;
}

Eigen::Vector2d half_field_of_view(const CameraIntrinsics& K) noexcept {
  const double left = K.cx_px + 0.5;
  const double right = static_cast<double>(K.width_px) - 0.5 - K.cx_px;
  const double top = K.cy_px + 0.5;
  const double bottom = static_cast<double>(K.height_px) - 0.5 - K.cy_px;
  return {std::atan(std::min(left, right) / K.fx_px), std::atan(std::min(top, bottom) / K.fy_px)};
}

Vector3d fov_angular_velocity(const Transform& X_BC, const Vector3d& p_BG, const Eigen::Vector2d& half_fov,
                              const VisualServoParams& params) noexcept {
  const Vector3d p_C = X_BC.R.transpose() * (p_BG - X_BC.p);
  constexpr double kHalfPi = 0.5 * std::numbers::pi;
  double ax = std::atan2(p_C.x(), p_C.z());
  double ay = std::atan2(p_C.y(), p_C.z());
  if (!(p_C.z() > 0.0)) {  // behind the camera: as far out as it gets, toward the side it is on
    ax = p_C.x() >= 0.0 ? kHalfPi : -kHalfPi;
    ay = p_C.y() >= 0.0 ? kHalfPi : -kHalfPi;
  }
  const double sx = std::max(0.0, std::abs(ax) - (half_fov.x() - params.fov_inset_rad - params.fov_band_rad));
  const double sy = std::max(0.0, std::abs(ay) - (half_fov.y() - params.fov_inset_rad - params.fov_band_rad));
  if (sx == 0.0 && sy == 0.0) return Vector3d::Zero();
  // A positive rotation about y_C turns z_C toward +x_C; a positive one about x_C turns it toward -y_C.
  const Vector3d omega_C(-std::copysign(sy, ay), std::copysign(sx, ax), 0.0);
  return params.gamma_fov_1_s * (X_BC.R * omega_C);
}

void servo_rhs(const KinematicsData& kin, const Transform& X_BO_estimate, const ServoObject& object,
               const VisualServoParams& params, const std::array<Eigen::Vector2d, kNumArms>& half_fov,
               const Vector12d& gains, const Vector12d& error_limits, Matrix12x15d& Ja, Vector12d& rhs,
               ServoTerms& terms) noexcept {
  terms.desired = desired_tool_poses(X_BO_estimate, object, params.standoff_m);
  terms.object_active = terms.body_active = terms.fov_active = false;
  Ja = kin.J;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const int r = task_row(arm);
    const Transform& X = kin.X_BT[a];
    const Transform& Xd = terms.desired.X_BT[a];
    Vector3d eps;
    double eta = 1.0;
    vector_quaternion(X.R * Xd.R.transpose(), eps, eta);
    const Matrix3d Js = vector_quaternion_jacobian(eps, eta);
    terms.error.segment<3>(r) = eps;
    terms.error.segment<3>(r + 3) = X.p - Xd.p;
    terms.pos_err_m[a] = (X.p - Xd.p).norm();
    terms.rot_err_rad[a] = rotation_angle_between(X.R, Xd.R);
    Ja.block<3, kNumJoints>(r, 0) = Js * kin.J.block<3, kNumJoints>(r, 0);

    // The potentials, as tool twists.
    const ServoContact& c = object.contacts[a];
    const Vector3d n_B = (X_BO_estimate.R * c.n_O).normalized();
    const Vector3d v_obj = object_wall_velocity(X.p, X_BO_estimate * c.p_O, n_B, params);
    const Vector3d v_body = body_wall_velocity(X.p, params);
    const Vector3d p_BG = X_BO_estimate * object.X_OG_target[a].p;
    const Vector3d w_fov = fov_angular_velocity(kin.X_BC[a], p_BG, half_fov[a], params);
    terms.object_active = terms.object_active || !v_obj.isZero(0.0);
    terms.body_active = terms.body_active || !v_body.isZero(0.0);
    terms.fov_active = terms.fov_active || !w_fov.isZero(0.0);
    terms.correction.segment<3>(r) = w_fov;
    terms.correction.segment<3>(r + 3) = v_obj + v_body;

    const Vector12d& k = gains;
    for (int i = 0; i < 6; ++i) {
      const auto ri = static_cast<Eigen::Index>(r + i);
      const double e = terms.error[ri];
      rhs[ri] = k[ri] * std::clamp(e, -error_limits[ri], error_limits[ri]);
    }
    rhs.segment<3>(r) -= Js * w_fov;
    rhs.segment<3>(r + 3) -= v_obj + v_body;
  }
}

Transform two_plane_object_pose(const Transform& X_BO_roll, const Vector3d& p_BP0, const Vector3d& p_BP1,
                                const Vector3d& p_OP0, const Vector3d& p_OP1) noexcept {
  const Vector3d d_B = p_BP1 - p_BP0;
  const Vector3d d_roll = X_BO_roll.R * (p_OP1 - p_OP0);
  if (!d_B.allFinite() || !d_roll.allFinite() || !X_BO_roll.R.allFinite() || d_B.norm() < 1e-3 || d_roll.norm() < 1e-3)
    return X_BO_roll;
  const Eigen::Quaterniond q_align = Eigen::Quaterniond::FromTwoVectors(d_roll, d_B);
  Transform X;
  X.R = q_align.toRotationMatrix() * X_BO_roll.R;
  X.p = 0.5 * (p_BP0 + p_BP1) - X.R * (0.5 * (p_OP0 + p_OP1));
  return X;
}

void ObjectPoseFilter::update(const Transform& X_BO_measured) noexcept {
  if (!X_BO_measured.R.allFinite() || !X_BO_measured.p.allFinite()) return;
  if (count_ == 0) {
    X_BO_ = X_BO_measured;
  } else {
    X_BO_.p = (1.0 - alpha_) * X_BO_.p + alpha_ * X_BO_measured.p;
    const Eigen::Quaterniond q0(X_BO_.R);
    const Eigen::Quaterniond q1(X_BO_measured.R);
    X_BO_.R = q0.slerp(alpha_, q1).normalized().toRotationMatrix();
  }
  ++count_;
}

}  // namespace dualarm::control
