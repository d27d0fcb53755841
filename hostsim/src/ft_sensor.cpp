#include <dualarm/hostsim/ft_sensor.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace dualarm::hostsim {

using control::ConfigError;
using control::Matrix3d;
using control::Transform;
using control::Vector3d;
using control::Vector6d;

namespace {

std::optional<ConfigError> positive(const char* field, double v) {
  if (!std::isfinite(v) || !(v > 0.0)) return ConfigError{field, "must be finite and > 0"};
  return std::nullopt;
}

std::optional<ConfigError> non_negative(const char* field, double v) {
  if (!std::isfinite(v) || v < 0.0) return ConfigError{field, "must be finite and >= 0"};
  return std::nullopt;
}

bool proper_rotation(const Matrix3d& R) {
  return R.allFinite() && (R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6 &&
         std::abs(R.determinant() - 1.0) <= 1e-6;
}

}  // namespace

std::optional<ConfigError> validate(const FtSensorParams& p) {
  if (auto e = positive("range_force_xy_n", p.range_force_xy_n)) return e;
  if (auto e = positive("range_force_z_n", p.range_force_z_n)) return e;
  if (auto e = positive("range_torque_nm", p.range_torque_nm)) return e;
  if (auto e = non_negative("noise_force_n", p.noise_force_n)) return e;
  if (auto e = non_negative("noise_torque_nm", p.noise_torque_nm)) return e;
  if (auto e = positive("resolution_force_n", p.resolution_force_n)) return e;
  if (auto e = positive("resolution_torque_nm", p.resolution_torque_nm)) return e;
  if (auto e = positive("sample_rate_hz", p.sample_rate_hz)) return e;
  if (p.sample_rate_hz > 1e6) return ConfigError{"sample_rate_hz", "must be <= 1e6"};
  if (!p.bias.allFinite()) return ConfigError{"bias", "must be finite"};
  if (auto e = non_negative("tool_mass_kg", p.tool_mass_kg)) return e;
  if (!p.p_SCm_S.allFinite()) return ConfigError{"p_SCm_S", "must be finite"};
  if (!p.X_FS.p.allFinite()) return ConfigError{"X_FS.p", "must be finite"};
  if (!proper_rotation(p.X_FS.R)) return ConfigError{"X_FS.R", "must be a proper rotation"};
  if (!p.X_ST.p.allFinite()) return ConfigError{"X_ST.p", "must be finite"};
  if (!proper_rotation(p.X_ST.R)) return ConfigError{"X_ST.R", "must be a proper rotation"};
  if (!p.gravity_B.allFinite()) return ConfigError{"gravity_B", "must be finite"};
  return std::nullopt;
}

FtSensorModel::FtSensorModel(const FtSensorParams& params) : params_(params), rng_(params.seed) {
  if (const auto e = validate(params)) {
    std::string what = e->field;
    what.append(": ").append(e->message);
    throw std::invalid_argument(what);
  }
}

std::int64_t FtSensorModel::sample_time_ns(std::int64_t k) const noexcept {
  return std::llround(static_cast<double>(k) * 1e9 / params_.sample_rate_hz);
}

Vector6d FtSensorModel::ideal_wrench_S(const Vector6d& wrench_on_pad_B, const Transform& X_BS) const noexcept {
  const Matrix3d R_SB = X_BS.R.transpose();
  const Vector3d f_S = R_SB * wrench_on_pad_B.tail<3>();
  const Vector3d g_S = params_.tool_mass_kg * (R_SB * params_.gravity_B);
  Vector6d w;
  w.head<3>() = R_SB * wrench_on_pad_B.head<3>() + params_.X_ST.p.cross(f_S) + params_.p_SCm_S.cross(g_S);
  w.tail<3>() = f_S + g_S;
  return w;
}

double FtSensorModel::standard_normal() noexcept {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // Uniforms in (0, 1) from the top 53 bits; Box-Muller (our own, for bit-identical runs).
  const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1p-53;
  const double u2 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1p-53;
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_normal_ = radius * std::sin(angle);
  has_spare_normal_ = true;
  return radius * std::cos(angle);
}

void FtSensorModel::update(const Vector6d& wrench_on_pad_B, const Transform& X_BS, std::int64_t t_ns) noexcept {
  if (stale_ || t_ns < 0) return;
  if (!wrench_on_pad_B.allFinite() || !X_BS.R.allFinite() || !X_BS.p.allFinite()) return;
  // The latest sample instant k with t_k <= t.
  auto k = static_cast<std::int64_t>(std::floor(static_cast<double>(t_ns) * 1e-9 * params_.sample_rate_hz));
  while (sample_time_ns(k + 1) <= t_ns) ++k;
  while (k > 0 && sample_time_ns(k) > t_ns) --k;
  if (k <= last_k_) return;  // zero-order hold
  last_k_ = k;

  const Vector6d ideal = ideal_wrench_S(wrench_on_pad_B, X_BS);
  const std::array<double, 6> range{params_.range_torque_nm,  params_.range_torque_nm,  params_.range_torque_nm,
                                    params_.range_force_xy_n, params_.range_force_xy_n, params_.range_force_z_n};
  bool saturated = false;
  Vector6d y;
  for (int i = 0; i < 6; ++i) {
    const bool torque = i < 3;
    const double sigma = torque ? params_.noise_torque_nm : params_.noise_force_n;
    const double res = torque ? params_.resolution_torque_nm : params_.resolution_force_n;
    const double r = range[static_cast<std::size_t>(i)];
    const double v = ideal[i] + params_.bias[i] + sigma * standard_normal();
    double q = std::round(v / res) * res;
    if (q > r || q < -r) {
      q = std::clamp(q, -r, r);
      saturated = true;
    }
    y[i] = q;
  }
  latest_.wrench_S = y;
  latest_.t_ns = sample_time_ns(k);
  latest_.sequence = static_cast<std::uint32_t>(static_cast<std::uint64_t>(k + 1) & 0xffffffffU);
  latest_.saturated = saturated;
}

}  // namespace dualarm::hostsim
