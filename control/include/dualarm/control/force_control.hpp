#pragma once
/// @file Squeeze-force control of an object held between the two contact pads (paper Sec. V.B,
/// eqs. 5-7; Sec. V.C, eqs. 15-17) and estimation of the object's weight. docs/force-control.md
/// states the equations as implemented, the parameters and the Appendix B stability result.
///
/// Sign conventions (all vectors in the base frame B):
///   F_L, F_R   forces the left / right pad exert ON the object [N]. (A wrist force/torque sensor
///              measures the opposite, the object on the pad; the caller negates and transports.)
///   h_LR       unit vector from the left contact to the right one; h_RL = -h_LR.
///   f_L = h_LR . F_L,  f_R = -h_LR . F_R      squeeze components (eq. 5: eta_L, eta_R); both are
///              positive when the pad pushes into the object.
///   F_g = m g  gravity force on the object; h_g = F_g / |F_g| (unit, "down"); eta_g = h_LR . F_g.
///   Static balance along the axis: F_L + F_R + F_g = 0 projected on h_LR gives
///              f_L - f_R + eta_g = 0   (eq. 15 with consistent signs).
///
/// Set-points (eq. 16, signs re-derived; the paper's text is garbled):
///   x      = h_LR . h_g,  alpha = alpha(x) of eq. 17 in [0, 1]
///   f_L^d  = eta_s - alpha eta_g,   f_R^d = eta_s + (1 - alpha) eta_g,   so f_R^d - f_L^d = eta_g
/// and the pad underneath carries the load: x > delta (right pad below) gives alpha = 0, the right
/// pad takes all of eta_g; x < -delta (left pad below) gives alpha = 1, eta_g < 0, the left pad
/// takes |eta_g|; a horizontal axis shares it and eta_g -> 0.
///
/// Pad velocities (eq. 6, generalized damper = integral force control), per pad i in {L, R}:
///   e_i     = f_i - f_i^d
///   zeta_i  = zeta(f_i; f_i^d, f_i^d + upper_offset, zeta_f)                     (eq. 7)
///   v_L     = -zeta_L K_f g(e_L) h_LR,    v_R = -zeta_R K_f g(e_R) h_RL = +zeta_R K_f g(e_R) h_LR
/// so an under-squeezed pad (e < 0) moves toward the object, an over-squeezed one backs away, and
/// it backs away slowly (zeta_f) when far above its set-point ("push in hard, back off slowly").
/// Each pad speed is clamped to max_speed. open_loop (K_f = 0, the paper's mode for very rigid
/// objects) commands no squeeze motion: the squeeze then comes from the grasp poses alone.

#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/status.hpp>
#include <dualarm/control/types.hpp>

#include <cstdint>
#include <optional>

namespace dualarm::control {

/// The dead zone g(.) of eq. 6: 0 for |x| <= width, x - width above, x + width below (continuous,
/// odd). A negative width is treated as 0. @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] double dead_zone(double x, double width) noexcept;

/// The direction-dependent gain zeta of eq. 7, with a continuous middle branch:
///   zeta = 1                                                    eta <  eta_d
///   zeta = (eta1 - zeta_f eta_d - (1 - zeta_f) eta) / (eta1 - eta_d)   eta_d <= eta < eta1
///   zeta = zeta_f                                               eta >= eta1
/// (zeta = 1 at eta_d, zeta_f at eta1). If eta1 <= eta_d the middle branch is empty (a step).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] double squeeze_gain_schedule(double eta, double eta_d, double eta1_d, double zeta_f) noexcept;

/// The load partition alpha(x) of eq. 17: 0 for x > delta, 1/2 - x / (2 delta) for |x| <= delta,
/// 1 for x < -delta. In [0, 1], continuous for delta > 0 (a step at 0 if delta <= 0).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] double load_partition(double x, double delta) noexcept;

/// Squeeze-control parameters. Defaults are the paper's where it gives them (zeta_f = 0.15).
struct SqueezeParams {
  double setpoint_n = 20.0;      ///< eta_s: nominal squeeze force per pad [N]
  double upper_offset_n = 10.0;  ///< eta1_d - eta_d: width of the back-off band of eq. 7 [N]
  double zeta_f = 0.15;          ///< back-off gain factor of eq. 7, in [0, 1)
  double gain_m_s_n = 4e-4;      ///< K_f: pad speed per newton of force error [m/s per N]
  double dead_zone_n = 0.3;      ///< half-width of the dead zone g(.) [N]
  double max_speed_m_s = 0.03;   ///< clamp on each pad's squeeze speed [m/s]
  bool open_loop = false;        ///< K_f = 0 mode for very rigid objects (no squeeze motion)
  double partition_delta = 0.3;  ///< delta of eq. 17 (on x = h_LR . h_g, dimensionless), (0, 1]
};

/// Checks every field (finite; setpoint, offset, max speed > 0; zeta_f in [0, 1); gain and dead
/// zone >= 0; delta in (0, 1]). @return the first error ("squeeze.<field>"), or nothing.
[[nodiscard]] std::optional<ConfigError> validate(const SqueezeParams& params);

/// Per-pad squeeze set-points of eq. 16.
struct SqueezeSetpoints {
  double f_L_n = 0.0;    ///< f_L^d [N]
  double f_R_n = 0.0;    ///< f_R^d [N]
  double alpha = 0.5;    ///< alpha(h_LR . h_g)
  double eta_g_n = 0.0;  ///< eta_g = h_LR . F_g with F_g = weight h_g [N]
};

/// Eq. 16: f_L^d = eta_s - alpha eta_g, f_R^d = eta_s + (1 - alpha) eta_g.
/// @param h_LR      unit squeeze axis, left contact to right contact
/// @param h_g       direction of gravity (normalized here; zero gives eta_g = 0)
/// @param weight_n  estimate of |F_g| [N] (LoadEstimator::weight_n())
/// The set-points are not clamped: with a heavy object and a small eta_s the top pad's set-point
/// can go below zero (contact lost); choose eta_s large enough (or check f_L_n/f_R_n).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] SqueezeSetpoints squeeze_setpoints(const SqueezeParams& params, const Vector3d& h_LR, const Vector3d& h_g,
                                                 double weight_n) noexcept;

/// Result of one squeeze-control evaluation.
struct SqueezeOutput {
  Vector3d v_L_B = Vector3d::Zero();  ///< left pad velocity along the axis (eq. 6) [m/s]
  Vector3d v_R_B = Vector3d::Zero();  ///< right pad velocity along the axis (eq. 6) [m/s]
  double f_L_n = 0.0;                 ///< measured squeeze component f_L = h_LR . F_L [N]
  double f_R_n = 0.0;                 ///< measured squeeze component f_R = -h_LR . F_R [N]
  double e_L_n = 0.0;                 ///< f_L - f_L^d [N]
  double e_R_n = 0.0;                 ///< f_R - f_R^d [N]
  double zeta_L = 1.0;                ///< eq. 7 gain used for the left pad
  double zeta_R = 1.0;                ///< eq. 7 gain used for the right pad
  Status status = Status::kOk;        ///< kNonFiniteInput: velocities zeroed
};

/// Eq. 6 with the dead zone and the gain schedule (see the file comment), each pad's speed clamped
/// to max_speed_m_s; open_loop gives zero velocities (the forces and errors are still reported).
/// @param F_L_B, F_R_B  forces of the pads on the object in B [N]
/// @param h_LR          unit squeeze axis
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] SqueezeOutput squeeze_velocities(const SqueezeParams& params, const SqueezeSetpoints& setpoints,
                                               const Vector3d& F_L_B, const Vector3d& F_R_B,
                                               const Vector3d& h_LR) noexcept;

/// The squeeze velocities as a 12-vector task velocity [0; v_L; 0; v_R] (the J^+ zeta K_f e_f term of
/// eq. 9 is J^+ of this). @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Vector12d squeeze_task_velocity(const SqueezeOutput& out) noexcept;

/// Weight estimation modes.
enum class LoadEstimatorMode : std::uint8_t {
  kConstant = 0,  ///< the paper: average -h_g . (F_L + F_R) over a window once, after latch()
  kOnline,        ///< beyond the paper: first-order low-pass of the same projection, gated
};

struct LoadEstimatorParams {
  LoadEstimatorMode mode = LoadEstimatorMode::kConstant;
  int window_samples = 250;       ///< kConstant: samples averaged after latch() (0.5 s at 500 Hz)
  double time_constant_s = 0.5;   ///< kOnline: low-pass time constant tau [s]
  double accel_limit_m_s2 = 0.5;  ///< kOnline: frozen while |a_object| exceeds this [m/s^2]
  double initial_weight_n = 0.0;  ///< weight_n() before any estimate [N]
};

/// Checks every field (window >= 1, tau > 0, accel limit > 0, finite initial weight >= 0).
[[nodiscard]] std::optional<ConfigError> validate(const LoadEstimatorParams& params);

/// Estimates |F_g| from the pad forces: in static balance F_L + F_R + F_g = 0, so the weight is
/// w = -h_g . (F_L + F_R).
///  - kConstant: latch() starts a window; the next window_samples calls of update() are averaged and
///    the mean is then held (latched() becomes true). Call latch() right after lift.
///  - kOnline: w <- w + (1 - exp(-dt / tau)) (z - w) with z = -h_g . (F_L + F_R), updated only while
///    set_lifted(true) and while the object's acceleration estimate (set_acceleration) is below
///    accel_limit_m_s2 (an accelerating object adds m a to the pad forces).
/// Fixed size; no allocation after construction.
class LoadEstimator {
 public:
  /// @throws std::invalid_argument if validate(params) fails (start-up only).
  explicit LoadEstimator(const LoadEstimatorParams& params = {});

  /// kConstant: start (or restart) the averaging window. @note Real-time safe.
  void latch() noexcept;
  /// kOnline: gate the filter (true once the object is lifted off its support). @note Real-time safe.
  void set_lifted(bool lifted) noexcept { lifted_ = lifted; }
  /// kOnline: the object's acceleration estimate in B [m/s^2] (e.g. from the commanded motion).
  /// @note Real-time safe.
  void set_acceleration(const Vector3d& a_BO_B) noexcept { accel_norm_ = a_BO_B.norm(); }
  /// Seed the estimate (e.g. kOnline from a constant latch). @note Real-time safe.
  void reset(double weight_n) noexcept;

  /// One sample. @param F_L_B, F_R_B pad forces on the object [N]; @param h_g unit gravity
  /// direction; @param dt_s sample period [s]. Non-finite samples are ignored.
  /// @note Real-time safe: no allocation, no locks, no throw.
  void update(const Vector3d& F_L_B, const Vector3d& F_R_B, const Vector3d& h_g, double dt_s) noexcept;

  /// The current estimate of |F_g| [N].
  [[nodiscard]] double weight_n() const noexcept { return weight_; }
  /// kConstant: a window has completed since the last latch(). kOnline: at least one filter update.
  [[nodiscard]] bool latched() const noexcept { return latched_; }
  /// kConstant: a window is being collected.
  [[nodiscard]] bool collecting() const noexcept { return collecting_; }
  [[nodiscard]] const LoadEstimatorParams& params() const noexcept { return params_; }

 private:
  LoadEstimatorParams params_;
  double weight_ = 0.0;
  double sum_ = 0.0;
  int count_ = 0;
  double accel_norm_ = 0.0;
  bool lifted_ = false;
  bool collecting_ = false;
  bool latched_ = false;
};

}  // namespace dualarm::control
