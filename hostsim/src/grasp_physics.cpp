#include <dualarm/hostsim/grasp_physics.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace dualarm::hostsim {

using control::Arm;
using control::Matrix3d;
using control::Transform;
using control::Vector3d;
using control::Vector6d;

namespace {

Matrix3d skew(const Vector3d& v) noexcept {
  Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

// Clamps |v| to at most `limit` (>= 0); returns true when it had to.
bool clamp_norm(Vector3d& v, double limit) noexcept {
  const double n = v.norm();
  if (n <= limit) return false;
  v = n > 0.0 ? Vector3d(v * (limit / n)) : Vector3d::Zero();
  return true;
}

constexpr double kCos60 = 0.5;

void check_param(const char* field, double v, bool allow_zero) {
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0)) {
    std::string what = field;
    what.append(allow_zero ? ": must be finite and >= 0" : ": must be finite and > 0");
    throw std::invalid_argument(what);
  }
}

}  // namespace

RigidObjectPhysics::RigidObjectPhysics(const config::ObjectParams& object, const PhysicsParams& params)
    : object_(object), params_(params) {
  if (const auto e = config::validate(object)) {
    std::string what = e->field;
    what.append(": ").append(e->message);
    throw std::invalid_argument(what);
  }
  // Optional in a data sheet, but the simulated contacts are made of them.
  if (!object.stiffness)
    throw std::invalid_argument("stiffness_curve: the simulator needs the object's contact stiffness (" + object.name +
                                ")");
  if (!object.friction_mu)
    throw std::invalid_argument("friction_mu: the simulator needs the object's pad friction (" + object.name + ")");
  check_param("substep_s", params.substep_s, false);
  if (!params.gravity_B.allFinite()) throw std::invalid_argument("gravity_B: must be finite");
  check_param("pad_tangential_stiffness_n_m", params.pad_tangential_stiffness_n_m, false);
  check_param("pad_tangential_damping_n_s_m", params.pad_tangential_damping_n_s_m, true);
  check_param("max_penetration_m", params.max_penetration_m, false);
  check_param("contact_face_radius_m", params.contact_face_radius_m, false);
  check_param("support_stiffness_n_m", params.support_stiffness_n_m, false);
  check_param("support_damping_ratio", params.support_damping_ratio, true);
  check_param("support_friction_mu", params.support_friction_mu, true);
  check_param("support_tangential_stiffness_n_m", params.support_tangential_stiffness_n_m, false);
  check_param("support_rolling_damping_n_m_s", params.support_rolling_damping_n_m_s, true);

  body_ = config::composite_inertia(object_);
  I_inv_O_ = body_.I_Cm_O.inverse();
  if (object_.sliding_mass) {
    const config::SlidingMass& s = *object_.sliding_mass;
    m_b_ = s.mass_kg;
    // Linear spring-damper impact: e = exp(-zeta pi / sqrt(1 - zeta^2)).
    const double ln_e = std::log(s.restitution);
    const double zeta = -ln_e / std::sqrt(std::numbers::pi * std::numbers::pi + ln_e * ln_e);
    c_wall_ = 2.0 * zeta * std::sqrt(s.wall_stiffness_n_m * s.mass_kg);
  }
  const double n_support = static_cast<double>(object_.num_support_points);
  c_support_ = 2.0 * params_.support_damping_ratio *
               std::sqrt(params_.support_stiffness_n_m * total_mass_kg() / n_support);
  reset(Transform::identity());
}

void RigidObjectPhysics::reset(const Transform& X_BO) {
  const Eigen::Quaterniond q(X_BO.R);
  q_BO_ = q.normalized();
  R_BO_ = q_BO_.toRotationMatrix();
  p_BCm_ = X_BO.p + R_BO_ * body_.p_OCm_O;
  v_BCm_.setZero();
  L_B_.setZero();
  s_ = 0.0;
  s_dot_ = 0.0;
  wall_contact_ = false;
  wall_impacts_ = 0;
  for (auto& c : contacts_) c = ContactState{};
  for (auto& w : wrench_pad_B_) w.setZero();
  for (auto& b : bristle_B_) b.setZero();
  torsion_angle_rad_.fill(0.0);
  for (auto& b : support_bristle_B_) b.setZero();
  support_touching_.fill(false);
  have_prev_pads_ = false;

  // The table sits where the lowest support points, sunk by their static deflection, rest.
  const Transform X = this->X_BO();
  double z_min = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < object_.num_support_points; ++k)
    z_min = std::min(z_min, (X * object_.support_points_O[k]).z());
  std::size_t n_low = 0;
  for (std::size_t k = 0; k < object_.num_support_points; ++k)
    if ((X * object_.support_points_O[k]).z() <= z_min + 1e-9) ++n_low;
  const double weight = total_mass_kg() * std::max(0.0, -params_.gravity_B.z());
  table_z_ = z_min + weight / (static_cast<double>(n_low) * params_.support_stiffness_n_m);
}

void RigidObjectPhysics::set_state(const Transform& X_BO, const Vector6d& V_BO) noexcept {
  q_BO_ = Eigen::Quaterniond(X_BO.R).normalized();
  R_BO_ = q_BO_.toRotationMatrix();
  p_BCm_ = X_BO.p + R_BO_ * body_.p_OCm_O;
  v_BCm_ = V_BO.tail<3>();
  L_B_ = I_B() * V_BO.head<3>();
}

Matrix3d RigidObjectPhysics::I_B() const noexcept { return R_BO_ * body_.I_Cm_O * R_BO_.transpose(); }

Vector3d RigidObjectPhysics::omega_B() const noexcept { return R_BO_ * (I_inv_O_ * (R_BO_.transpose() * L_B_)); }

Transform RigidObjectPhysics::X_BO() const noexcept { return {R_BO_, p_BCm_ - R_BO_ * body_.p_OCm_O}; }

Vector6d RigidObjectPhysics::V_BO() const noexcept {
  Vector6d V;
  V << omega_B(), v_BCm_;
  return V;
}

Vector6d RigidObjectPhysics::wrench_on_pad_B(Arm arm) const noexcept {
  return wrench_pad_B_[static_cast<std::size_t>(control::arm_index(arm))];
}

const ContactState& RigidObjectPhysics::contact(Arm arm) const noexcept {
  return contacts_[static_cast<std::size_t>(control::arm_index(arm))];
}

bool RigidObjectPhysics::on_support() const noexcept {
  if (!params_.support_enabled) return false;
  for (std::size_t k = 0; k < object_.num_support_points; ++k)
    if (support_touching_[k]) return true;
  return false;
}

void RigidObjectPhysics::set_friction_scale(double s) noexcept {
  if (std::isfinite(s) && s >= 0.0) friction_scale_ = s;
}

void RigidObjectPhysics::set_stiffness_scale(double s) noexcept {
  if (std::isfinite(s) && s >= 0.0) stiffness_scale_ = s;
}

void RigidObjectPhysics::set_external_force_B(const Vector3d& f, const Vector3d& p_B) noexcept {
  if (!f.allFinite() || !p_B.allFinite()) return;
  f_ext_B_ = f;
  p_ext_O_ = X_BO().inverse() * p_B;
}

double RigidObjectPhysics::mechanical_energy_j() const noexcept {
  const Vector3d w = omega_B();
  double e = 0.5 * body_.mass_kg * v_BCm_.squaredNorm() + 0.5 * w.dot(L_B_) -
             body_.mass_kg * params_.gravity_B.dot(p_BCm_);
  if (m_b_ > 0.0) {
    const config::SlidingMass& sm = *object_.sliding_mass;
    const Vector3d r = R_BO_ * (sm.p_O + s_ * sm.axis_O - body_.p_OCm_O);
    const Vector3d v_b = v_BCm_ + w.cross(r) + s_dot_ * (R_BO_ * sm.axis_O);
    e += 0.5 * m_b_ * v_b.squaredNorm() - m_b_ * params_.gravity_B.dot(p_BCm_ + r);
  }
  return e;
}

void RigidObjectPhysics::step(const std::array<Transform, 2>& X_BT, const std::array<Vector6d, 2>& V_BT,
                              double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  if (!have_prev_pads_) {
    X_BT_prev_ = X_BT;
    have_prev_pads_ = true;
  }
  const double n_real = std::ceil(dt / params_.substep_s - 1e-9);
  const int n = std::max(1, static_cast<int>(std::min(n_real, 1e6)));
  const double h = dt / n;
  std::array<Eigen::Quaterniond, 2> q0, q1;
  for (std::size_t i = 0; i < 2; ++i) {
    q0[i] = Eigen::Quaterniond(X_BT_prev_[i].R).normalized();
    q1[i] = Eigen::Quaterniond(X_BT[i].R).normalized();
  }
  std::array<Transform, 2> X_k;
  for (int k = 1; k <= n; ++k) {
    const double a = static_cast<double>(k) / n;
    for (std::size_t i = 0; i < 2; ++i) {
      X_k[i].R = q0[i].slerp(a, q1[i]).toRotationMatrix();
      X_k[i].p = X_BT_prev_[i].p + a * (X_BT[i].p - X_BT_prev_[i].p);
    }
    substep(X_k, V_BT, h);
  }
  X_BT_prev_ = X_BT;
}

void RigidObjectPhysics::substep(const std::array<Transform, 2>& X_BT, const std::array<Vector6d, 2>& V_BT,
                                 double h) noexcept {
  const Vector3d w = omega_B();
  const double M = body_.mass_kg;
  Vector3d F = M * params_.gravity_B;
  Vector3d tau = Vector3d::Zero();

  if (f_ext_B_.squaredNorm() > 0.0) {
    const Vector3d p = X_BO() * p_ext_O_;
    F += f_ext_B_;
    tau += (p - p_BCm_).cross(f_ext_B_);
  }
  for (int i = 0; i < 2; ++i)
    pad_contact(i, X_BT[static_cast<std::size_t>(i)], V_BT[static_cast<std::size_t>(i)], w, h, F, tau);
  if (params_.support_enabled) support_contacts(w, h, F, tau);

  const Matrix3d I = I_B();
  Vector3d a_cm, tau_eff;
  if (m_b_ > 0.0) {
    const config::SlidingMass& sm = *object_.sliding_mass;
    const Vector3d& g = params_.gravity_B;
    const Vector3d r = R_BO_ * (sm.p_O + s_ * sm.axis_O - body_.p_OCm_O);
    const Vector3d ax = R_BO_ * sm.axis_O;
    const Vector3d c = w.cross(w.cross(r)) + 2.0 * s_dot_ * w.cross(ax);
    // Axial force on the particle: walls (never pulling) and rolling resistance.
    double F_ax = -sm.damping_n_s_m * s_dot_;
    const double over = std::abs(s_) - sm.half_travel_m;
    const bool touching = over > 0.0;
    if (touching) {
      const double sign = s_ > 0.0 ? 1.0 : -1.0;
      const double push = std::max(0.0, sm.wall_stiffness_n_m * over + c_wall_ * sign * s_dot_);
      F_ax -= sign * push;
      if (!wall_contact_) ++wall_impacts_;
    }
    wall_contact_ = touching;
    const Matrix3d S = skew(r);
    const Vector3d rxa = r.cross(ax);
    Eigen::Matrix<double, 7, 7> A;
    A.block<3, 3>(0, 0) = (M + m_b_) * Matrix3d::Identity();
    A.block<3, 3>(0, 3) = -m_b_ * S;
    A.block<3, 1>(0, 6) = m_b_ * ax;
    A.block<3, 3>(3, 0) = m_b_ * S;
    A.block<3, 3>(3, 3) = I - m_b_ * S * S;
    A.block<3, 1>(3, 6) = m_b_ * rxa;
    A.block<1, 3>(6, 0) = m_b_ * ax.transpose();
    A.block<1, 3>(6, 3) = m_b_ * rxa.transpose();
    A(6, 6) = m_b_;
    Eigen::Matrix<double, 7, 1> b;
    b.segment<3>(0) = F + m_b_ * g - m_b_ * c;
    b.segment<3>(3) = tau - w.cross(I * w) - m_b_ * r.cross(c - g);
    b(6) = m_b_ * ax.dot(g - c) + F_ax;
    const Eigen::Matrix<double, 7, 1> x = A.ldlt().solve(b);
    a_cm = x.segment<3>(0);
    const Vector3d alpha = x.segment<3>(3);
    const double s_ddot = x(6);
    const Vector3d acc_b = a_cm + alpha.cross(r) + c + s_ddot * ax;
    tau_eff = tau - m_b_ * r.cross(acc_b - g);  // = I alpha + w x I w
    s_dot_ += s_ddot * h;
    s_ += s_dot_ * h;
  } else {
    a_cm = F / M;
    tau_eff = tau;
  }

  // Semi-implicit Euler: velocities first, then positions with the new velocities.
  v_BCm_ += a_cm * h;
  p_BCm_ += v_BCm_ * h;
  L_B_ += tau_eff * h;
  const Vector3d w_new = omega_B();
  const double angle = w_new.norm() * h;
  if (angle > 0.0) {
    q_BO_ = Eigen::Quaterniond(Eigen::AngleAxisd(angle, w_new / w_new.norm())) * q_BO_;
    q_BO_.normalize();
    R_BO_ = q_BO_.toRotationMatrix();
  }
}

void RigidObjectPhysics::pad_contact(int i, const Transform& X_BT, const Vector6d& V_BT, const Vector3d& w, double h,
                                     Vector3d& F_B, Vector3d& tau_B) noexcept {
  const auto iu = static_cast<std::size_t>(i);
  ContactState& cs = contacts_[iu];
  Vector6d& wrench = wrench_pad_B_[iu];
  const config::ContactPlane& plane = object_.contacts[iu];
  const Vector3d n = R_BO_ * plane.n_O;
  const Vector3d c = X_BO() * plane.p_O;
  const Vector3d& p_T = X_BT.p;
  const Vector3d z_T = X_BT.R.col(2);
  const double d = (c - p_T).dot(n);
  const Vector3d lateral = (p_T - c) - (p_T - c).dot(n) * n;

  const bool touching = d > 0.0 && d < params_.max_penetration_m && -z_T.dot(n) > kCos60 &&
                        lateral.norm() <= params_.contact_face_radius_m;
  if (!touching) {
    const double slip = cs.slip_distance_m;
    cs = ContactState{};
    cs.slip_distance_m = slip;
    wrench.setZero();
    bristle_B_[iu].setZero();
    torsion_angle_rad_[iu] = 0.0;
    return;
  }

  const double r_pad = object_.pad_radius_m;
  const double mu = *object_.friction_mu * friction_scale_;
  const double k_t = params_.pad_tangential_stiffness_n_m;
  const double c_t = params_.pad_tangential_damping_n_s_m;
  const Vector3d q = p_T + d * n;  // surface point at the pad
  const Vector3d& w_T = V_BT.head<3>();
  const Vector3d v_obj = v_BCm_ + w.cross(q - p_BCm_);
  const Vector3d v_pad = V_BT.tail<3>() + w_T.cross(q - p_T);
  const Vector3d v_rel = v_pad - v_obj;
  const double d_dot = -v_rel.dot(n);

  // Normal: curve plus damping, never pulling.
  const double F_n = std::max(0.0, stiffness_scale_ * object_.stiffness->force_n(d) + object_.damping_n_s_m * d_dot);

  // Tangential bristle, re-projected on the current tangent plane.
  const Vector3d v_t = v_rel - v_rel.dot(n) * n;
  Vector3d& z = bristle_B_[iu];
  z -= z.dot(n) * n;
  z += v_t * h;
  Vector3d F_t = -(k_t * z + c_t * v_t);
  bool slipping = false;
  const double limit_t = mu * F_n;
  if (clamp_norm(F_t, limit_t)) {
    const Vector3d z_new = -F_t / k_t;
    cs.slip_distance_m += (z - z_new).norm();
    z = z_new;
    slipping = true;
  }

  // Torsion about the normal: a rotational bristle of the disc (polar moment r^2/2).
  const Vector3d w_rel = w_T - w;
  const double w_n = w_rel.dot(n);
  const double k_tor = k_t * r_pad * r_pad / 2.0;
  const double c_tor = c_t * r_pad * r_pad / 2.0;
  double& phi = torsion_angle_rad_[iu];
  phi += w_n * h;
  double M_n = -(k_tor * phi + c_tor * w_n);
  const double limit_n = (2.0 / 3.0) * mu * F_n * r_pad;
  if (std::abs(M_n) > limit_n) {
    M_n = std::copysign(limit_n, M_n);
    phi = -M_n / k_tor;
    slipping = true;
  }

  // Tilt (rolling) resistance of the pressed disc (second moment r^2/4), saturating when the
  // pressure centre reaches half the radius.
  const double k_n = stiffness_scale_ * object_.stiffness->stiffness_n_m(d);
  const Vector3d w_perp = w_rel - w_n * n;
  Vector3d M_tilt = k_n * r_pad * r_pad / 4.0 * z_T.cross(-n) - object_.damping_n_s_m * r_pad * r_pad / 4.0 * w_perp;
  clamp_norm(M_tilt, F_n * r_pad / 2.0);

  const Vector3d F_pad = F_n * n + F_t;
  const Vector3d M_pad = M_n * n + M_tilt;
  wrench.head<3>() = M_pad + (q - p_T).cross(F_pad);
  wrench.tail<3>() = F_pad;
  F_B -= F_pad;
  tau_B += -M_pad + (q - p_BCm_).cross(-F_pad);

  cs.in_contact = true;
  cs.penetration_m = d;
  cs.normal_force_n = F_n;
  cs.tangential_force_B = F_t;
  cs.torsion_nm = M_n;
  cs.slipping = slipping;
}

void RigidObjectPhysics::support_contacts(const Vector3d& w, double h, Vector3d& F_B, Vector3d& tau_B) noexcept {
  const Transform X = X_BO();
  const double k = params_.support_stiffness_n_m;
  const double k_t = params_.support_tangential_stiffness_n_m;
  const double c_t = 2.0 * params_.support_damping_ratio *
                     std::sqrt(k_t * total_mass_kg() / static_cast<double>(object_.num_support_points));
  int touching = 0;
  for (std::size_t j = 0; j < object_.num_support_points; ++j) {
    const Vector3d p = X * object_.support_points_O[j];
    const double pen = table_z_ - p.z();
    Vector3d& z = support_bristle_B_[j];
    if (!(pen > 0.0)) {
      support_touching_[j] = false;
      z.setZero();
      continue;
    }
    support_touching_[j] = true;
    ++touching;
    const Vector3d v = v_BCm_ + w.cross(p - p_BCm_);
    const double F_n = std::max(0.0, k * pen - c_support_ * v.z());
    const Vector3d v_t(v.x(), v.y(), 0.0);
    z += v_t * h;
    Vector3d F_t = -(k_t * z + c_t * v_t);
    if (clamp_norm(F_t, params_.support_friction_mu * F_n)) z = -F_t / k_t;
    const Vector3d f = F_t + Vector3d(0.0, 0.0, F_n);
    F_B += f;
    tau_B += (p - p_BCm_).cross(f);
  }
  tau_B -= params_.support_rolling_damping_n_m_s * touching / static_cast<double>(object_.num_support_points) * w;
}

}  // namespace dualarm::hostsim
