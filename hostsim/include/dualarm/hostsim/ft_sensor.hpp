#pragma once
/// @file The wrist force/torque sensor model: an ATI Mini45 (SI-290-10) between the flange and
/// the contact pad (paper Sec. V.B: the squeeze force eta = h_LR^T F from these sensors).
///
/// Frames: B base, F flange, S sensor (its measurement frame, on the tool-side face), T pad
/// centre. Wrenches are [torque; force].
///
/// The measurement at a sample instant, from the true wrench w_T = [tau; f] of the object on the
/// pad (about T, in B) and the sensor pose X_BS:
///   f_S   = R_BS^T f + m_tool R_BS^T g_B
///   tau_S = R_BS^T tau + p_ST_S x (R_BS^T f) + p_SCm_S x (m_tool R_BS^T g_B)
///   y     = clamp(round((w_S + bias + n) / res) res, -range, +range),  n ~ N(0, sigma^2) per axis
/// (the tool beyond the sensor is rigid: its weight at p_SCm_S adds; its inertia is neglected).
/// `saturated` is set when any axis was clamped.
///
/// Timing: the sensor samples at t_k = round(k 1e9 / sample_rate_hz) ns, k = 0, 1, 2, ...
/// update(w, X_BS, t) produces a new sample when an instant t_k <= t lies after the last one:
/// the sample carries t_ns = t_k of the latest such instant, sequence = k + 1 (mod 2^32; the
/// samples in between are taken as lost by this zero-order hold) and is computed from the inputs
/// of this call; otherwise latest() is held. Noise is drawn per produced sample from
/// std::mt19937_64(seed) with our own Box-Muller transform, so runs are bit-identical for a given
/// seed and call sequence. Stale mode (fault injection) stops producing samples: sequence, t_ns
/// and the wrench freeze.

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/types.hpp>

#include <cstdint>
#include <optional>
#include <random>

namespace dualarm::hostsim {

/// Parameters of one sensor. Defaults: ATI Mini45 SI-290-10 datasheet ranges and resolutions,
/// the geometry of config/robots/sda10.yaml (sensor 15.7 mm thick, pad centre 75 mm from the
/// flange). Checked by validate().
struct FtSensorParams {
  double range_force_xy_n = 290;                       ///< saturation of fx, fy [N], > 0
  double range_force_z_n = 580;                        ///< saturation of fz [N], > 0
  double range_torque_nm = 10;                         ///< saturation of tx, ty, tz [N m], > 0
  double noise_force_n = 0.06;                         ///< standard deviation per force axis [N], >= 0
  double noise_torque_nm = 0.0015;                     ///< standard deviation per torque axis [N m], >= 0
  double resolution_force_n = 1.0 / 16;                ///< force quantum [N], > 0
  double resolution_torque_nm = 1.0 / 752;             ///< torque quantum [N m], > 0
  double sample_rate_hz = 7000;                        ///< [Hz], in (0, 1e6]
  control::Vector6d bias = control::Vector6d::Zero();  ///< added offset [torque; force], in S
  std::uint64_t seed = 1;                              ///< noise generator seed
  double tool_mass_kg = 0.12;                          ///< pad + adapter beyond the sensor [kg], >= 0
  control::Vector3d p_SCm_S{0.0, 0.0, 0.03};           ///< its centre of mass in S [m]
  control::Transform X_FS{control::Matrix3d::Identity(), control::Vector3d(0.0, 0.0, 0.0157)};
  control::Transform X_ST{control::Matrix3d::Identity(), control::Vector3d(0.0, 0.0, 0.0593)};
  control::Vector3d gravity_B{0.0, 0.0, -config::kStandardGravity_m_s2};  ///< [m/s^2]
};

/// Checks every field (finite; ranges, resolutions, rate > 0; noise, tool mass >= 0; rate
/// <= 1 MHz; proper rotations within 1e-6). @return the first error, field named as in
/// FtSensorParams, or nothing.
[[nodiscard]] std::optional<control::ConfigError> validate(const FtSensorParams& params);

/// One measurement.
struct FtSample {
  /// [torque; force] applied by the environment and the tool's weight on the sensor's tool side,
  /// about S, in S [N m; N].
  control::Vector6d wrench_S = control::Vector6d::Zero();
  std::int64_t t_ns = 0;       ///< sample instant [ns]
  std::uint32_t sequence = 0;  ///< k + 1 of the sample instant (0: no sample yet)
  bool saturated = false;      ///< some axis was clamped at its range
};

/// The sensor (model in the file comment). One thread.
class FtSensorModel {
 public:
  /// @throws std::invalid_argument "<field>: <reason>" when validate(params) fails.
  explicit FtSensorModel(const FtSensorParams& params);

  /// Given the true wrench of the object on the pad (about the pad centre, in B) and the sensor
  /// pose X_BS, produces the measurement at time t_ns if a sample instant has passed.
  /// Non-finite inputs produce no sample.
  /// @note Real-time safe: no allocation, no locks, no throw.
  void update(const control::Vector6d& wrench_on_pad_B, const control::Transform& X_BS, std::int64_t t_ns) noexcept;
  const FtSample& latest() const noexcept { return latest_; }
  void set_bias(const control::Vector6d& bias) noexcept { params_.bias = bias; }
  /// Stops (true) or resumes (false) producing new samples: the ft-stale fault.
  void set_stale(bool stale) noexcept { stale_ = stale; }
  bool stale() const noexcept { return stale_; }

  /// The noiseless, unquantised, unsaturated wrench in S for these inputs (for tests and logs).
  [[nodiscard]] control::Vector6d ideal_wrench_S(const control::Vector6d& wrench_on_pad_B,
                                                 const control::Transform& X_BS) const noexcept;
  /// The sample instant t_k [ns].
  [[nodiscard]] std::int64_t sample_time_ns(std::int64_t k) const noexcept;
  const FtSensorParams& params() const noexcept { return params_; }

 private:
  double standard_normal() noexcept;

  FtSensorParams params_;
  FtSample latest_;
  std::int64_t last_k_ = -1;
  bool stale_ = false;
  std::mt19937_64 rng_;
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

}  // namespace dualarm::hostsim
