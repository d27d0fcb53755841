#include <dualarm/control/force_control.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dualarm::control {
namespace {

bool finite(double v) noexcept { return std::isfinite(v); }

// v clamped to |v| <= vmax along its own direction.
Vector3d clamp_norm(const Vector3d& v, double vmax) noexcept {
  const double n = v.norm();
  return n > vmax ? Vector3d(v * (vmax / n)) : v;
}

}  // namespace

double dead_zone(double x, double width) noexcept {
  const double w = std::max(width, 0.0);
  if (x > w) return x - w;
  if (x < -w) return x + w;
  return 0.0;
}

double squeeze_gain_schedule(double eta, double eta_d, double eta1_d, double zeta_f) noexcept {
  if (eta < eta_d) return 1.0;
  if (eta >= eta1_d) return zeta_f;
  // eta_d <= eta < eta1_d, so eta1_d > eta_d here.
  return (eta1_d - zeta_f * eta_d - (1.0 - zeta_f) * eta) / (eta1_d - eta_d);
}

double load_partition(double x, double delta) noexcept {
  if (delta <= 0.0) return x > 0.0 ? 0.0 : (x < 0.0 ? 1.0 : 0.5);
  if (x > delta) return 0.0;
  if (x < -delta) return 1.0;
  return 0.5 - x / (2.0 * delta);
}

std::optional<ConfigError> validate(const SqueezeParams& p) {
  if (!finite(p.setpoint_n) || p.setpoint_n <= 0.0) return ConfigError{"squeeze.setpoint_n", "must be positive"};
  if (!finite(p.upper_offset_n) || p.upper_offset_n <= 0.0)
    return ConfigError{"squeeze.upper_offset_n", "must be positive (eta1_d > eta_d)"};
  if (!finite(p.zeta_f) || p.zeta_f < 0.0 || p.zeta_f >= 1.0) return ConfigError{"squeeze.zeta_f", "must be in [0, 1)"};
  if (!finite(p.gain_m_s_n) || p.gain_m_s_n < 0.0) return ConfigError{"squeeze.gain_m_s_n", "must be non-negative"};
  if (!finite(p.dead_zone_n) || p.dead_zone_n < 0.0) return ConfigError{"squeeze.dead_zone_n", "must be non-negative"};
  if (!finite(p.max_speed_m_s) || p.max_speed_m_s <= 0.0)
    return ConfigError{"squeeze.max_speed_m_s", "must be positive"};
  if (!finite(p.partition_delta) || p.partition_delta <= 0.0 || p.partition_delta > 1.0)
    return ConfigError{"squeeze.partition_delta", "must be in (0, 1]"};
  return std::nullopt;
}

SqueezeSetpoints squeeze_setpoints(const SqueezeParams& params, const Vector3d& h_LR, const Vector3d& h_g,
                                   double weight_n) noexcept {
  SqueezeSetpoints s;
  const double ng = h_g.norm();
  const double x = (ng > 1e-12 && std::isfinite(ng)) ? h_LR.dot(h_g) / ng : 0.0;
  const double w = std::isfinite(weight_n) ? weight_n : 0.0;
  s.alpha = load_partition(x, params.partition_delta);
  s.eta_g_n = w * x;
  s.f_L_n = params.setpoint_n - s.alpha * s.eta_g_n;
  s.f_R_n = params.setpoint_n + (1.0 - s.alpha) * s.eta_g_n;
  return s;
}

SqueezeOutput squeeze_velocities(const SqueezeParams& params, const SqueezeSetpoints& sp, const Vector3d& F_L_B,
                                 const Vector3d& F_R_B, const Vector3d& h_LR) noexcept {
  SqueezeOutput out;
  if (!F_L_B.allFinite() || !F_R_B.allFinite() || !h_LR.allFinite() || !finite(sp.f_L_n) || !finite(sp.f_R_n)) {
    out.status = Status::kNonFiniteInput;
    return out;
  }
  out.f_L_n = h_LR.dot(F_L_B);
  out.f_R_n = -h_LR.dot(F_R_B);
  out.e_L_n = out.f_L_n - sp.f_L_n;
  out.e_R_n = out.f_R_n - sp.f_R_n;
  out.zeta_L = squeeze_gain_schedule(out.f_L_n, sp.f_L_n, sp.f_L_n + params.upper_offset_n, params.zeta_f);
  out.zeta_R = squeeze_gain_schedule(out.f_R_n, sp.f_R_n, sp.f_R_n + params.upper_offset_n, params.zeta_f);
  if (params.open_loop) return out;
  const double k = params.gain_m_s_n;
  out.v_L_B = clamp_norm(-out.zeta_L * k * dead_zone(out.e_L_n, params.dead_zone_n) * h_LR, params.max_speed_m_s);
  out.v_R_B = clamp_norm(out.zeta_R * k * dead_zone(out.e_R_n, params.dead_zone_n) * h_LR, params.max_speed_m_s);
  return out;
}

Vector12d squeeze_task_velocity(const SqueezeOutput& out) noexcept {
  Vector12d v = Vector12d::Zero();
  v.segment<3>(task_row(Arm::kLeft) + 3) = out.v_L_B;
  v.segment<3>(task_row(Arm::kRight) + 3) = out.v_R_B;
  return v;
}

std::optional<ConfigError> validate(const LoadEstimatorParams& p) {
  if (p.window_samples < 1) return ConfigError{"load.window_samples", "must be at least 1"};
  if (!finite(p.time_constant_s) || p.time_constant_s <= 0.0)
    return ConfigError{"load.time_constant_s", "must be positive"};
  if (!finite(p.accel_limit_m_s2) || p.accel_limit_m_s2 <= 0.0)
    return ConfigError{"load.accel_limit_m_s2", "must be positive"};
  if (!finite(p.initial_weight_n) || p.initial_weight_n < 0.0)
    return ConfigError{"load.initial_weight_n", "must be non-negative"};
  return std::nullopt;
}

LoadEstimator::LoadEstimator(const LoadEstimatorParams& params) : params_(params) {
  if (auto e = validate(params)) throw std::invalid_argument(e->field + ": " + e->message);
  weight_ = params.initial_weight_n;
}

void LoadEstimator::latch() noexcept {
  sum_ = 0.0;
  count_ = 0;
  collecting_ = true;
}

void LoadEstimator::reset(double weight_n) noexcept {
  if (std::isfinite(weight_n)) weight_ = weight_n;
  collecting_ = false;
  sum_ = 0.0;
  count_ = 0;
}

void LoadEstimator::update(const Vector3d& F_L_B, const Vector3d& F_R_B, const Vector3d& h_g, double dt_s) noexcept {
  if (!F_L_B.allFinite() || !F_R_B.allFinite() || !h_g.allFinite()) return;
  const double z = -h_g.dot(F_L_B + F_R_B);
  if (params_.mode == LoadEstimatorMode::kConstant) {
    if (!collecting_) return;
    sum_ += z;
    if (++count_ >= params_.window_samples) {
      weight_ = sum_ / count_;
      collecting_ = false;
      latched_ = true;
    }
    return;
  }
  if (!lifted_ || accel_norm_ > params_.accel_limit_m_s2 || !(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const double a = -std::expm1(-dt_s / params_.time_constant_s);  // 1 - exp(-dt / tau)
  weight_ += a * (z - weight_);
  latched_ = true;
}

}  // namespace dualarm::control
