#pragma once
/// @file Grasp monitors: the "loop break" conditions of the paper's state machine (Fig. 11: "the
/// measured forces detecting a slipped grasp or a crushing force"), plus sensor-health checks.
/// docs/monitors.md states every rule with its bound and the measured detection latencies.
///
/// Conventions (all vectors in the base frame B):
///   F_L, F_R   force each pad exerts ON the object [N]
///   h_LR       unit vector from the left contact to the right contact
///   n_i        pad normal pointing into the object (z_T in B); n_L ~ h_LR, n_R ~ -h_LR
///   h_g        unit vector in the direction of gravity (down)
///   f_L = h_LR . F_L,  f_R = -h_LR . F_R                squeeze per pad (paper eq. 5), > 0 pushing
///   N_i = n_i . F_i                                      normal force per pad
///   t_i = |F_i - N_i n_i|                                tangential force per pad
///   r_i = t_i / N_i                                      friction use per pad (slip ratio)
///   S   = -h_g . (F_L + F_R)                             support the pads give against gravity
///   D   = W_hat - S                                      support deficit (W_hat the weight estimate)
///
/// Filtering: the force-based slip rules read a moving average of the last `filter_samples` (<= 4)
/// force samples per pad; crush and contact loss read the raw sample (they must be fast, and their
/// thresholds sit > 30 sigma of the 0.06 N sensor noise away from nominal).
///
/// Rules (k counts consecutive cycles of period T = period_s; "cycle 0" is the cycle on which the
/// condition first holds, so a rule needing k cycles fires on cycle k-1):
///   crush (a)   f_i > crush_limit_n for crush_cycles cycles (default 2: <= 2 cycles = 4 ms after the
///               raw squeeze crosses the limit).
///   crush (b)   apparent contact stiffness rising: while in contact (mean squeeze >= contact_lost_n)
///               and closing (pad_closing_speed_m_s < -stiffness_min_closing_speed_m_s), the secant
///               k = d(mean f) / d(-separation) is taken over every stiffness_window_m of closing
///               (a segment is dropped if it takes longer than stiffness_window_max_s or the pads stop
///               closing; force and separation pass through the same moving average so that their lags
///               cancel). The secant over the first two consecutive segments ending at mean f >=
///               stiffness_ref_fraction x mean setpoint sets k_grasp (normally during the approach
///               to the squeeze setpoint); stiffness_segments consecutive segments with k > stiffness_rise_ratio x
///               k_grasp latch crush. Bound: (stiffness_segments + 1) x stiffness_window_m / |v_close|
///               after the stiffening (60 ms at 5 mm/s with the defaults). Disarmed until k_grasp exists;
///               re-armed for a new grasp once the pads are out of contact and not squeezing.
///   slip (a)    squeeze loss: squeezing and filtered f_i < squeeze_loss_fraction x E_i for slip_cycles
///               cycles, E_i = min(f_i setpoint, peak filtered f_i since squeezing began): the squeeze
///               the grasp had established, so a squeeze still building up after contact or a raised
///               setpoint (the paper goes to 60 N) is not a loss.
///   slip (b)    friction use: squeezing, filtered N_i >= contact_lost_n and r_i > slip_ratio_fraction
///               x mu_nominal for slip_cycles cycles.
///   slip (c)    support deficit: lifted, W_hat > 0 and filtered D > support_deficit_n for slip_cycles
///               cycles (the object accelerating down out of the grasp at D / m).
///   slip (d)    relative motion: squeezing, the separation closed by >= slip_closing_m over the last
///               slip_window_cycles cycles while the filtered mean squeeze rose by < slip_rise_min_n
///               over the same window (apparent stiffness below slip_rise_min_n / slip_closing_m), for
///               slip_cycles cycles: the pads chase an object sliding out from between them.
///               Bounds (a)-(c): after a step of the raw signal through the threshold the filter
///               crosses within filter_samples - 1 cycles, so the rule fires within
///               (filter_samples - 1) + (slip_cycles - 1) cycles (5 cycles = 10 ms with the defaults);
///               for a ramp, count from the cycle the filtered value crosses. (d): the time to close
///               slip_closing_m plus slip_cycles - 1 cycles (<= 7 cycles = 14 ms at 10 mm/s).
///   slip (e)    inertia-compensated support deficit (needs no latched weight): squeezing, and lifted or
///               the object rising faster than balance_lift_speed_m_s (a lift in progress); a_O, v_O the
///               object's acceleration and velocity from the pads' kinematics (differences of p_object_B
///               over balance_accel_cycles cycles), a_up = -h_g . a_O; the reference weight W_ref = W_hat
///               when latched, else the monitor's own: w_c = S g / (g + a_up), followed with
///               balance_ref_rise_time_constant_s when rising and balance_ref_time_constant_s when
///               falling (frozen while the deficit exceeds half the threshold), restarted at each lift;
///               the rule arms once |D_e| < threshold / 2 for balance_settle_s (until then the reference
///               follows w_c both ways: after lift-off the object rings on the pads' shear compliance);
///               D_e = W_ref (g + a_up) / g - S; fires when D_e > balance_deficit_n +
///               balance_deficit_fraction x W_ref for slip_cycles cycles: the pads fail to give the
///               force a rigidly held object needs, i.e. the object accelerates relative to the pads.
///               Same bound as (a)-(c) after a step of the support. Blind to a slide at constant
///               speed (no force is missing) and to a grasp that never carried the weight.
///   force_regulation  the squeeze is no longer regulated (the paper's uncompensated tilt "failed ...
///               due to force overshoot", Fig. 21): squeezing, the pad's filtered squeeze has once stayed
///               within 1 N of its set-point for regulation_settle_s since squeezing began (so the first
///               squeeze and its overshoot are not counted), and then |f_i - f_i^d| > regulation_error_n
///               for regulation_s (bound: regulation_s + 3 cycles after the raw error steps past it).
///   contact_lost  squeezing and raw N_i < contact_lost_n for contact_lost_cycles cycles (3 = 6 ms).
///   ft_saturation either sensor reports saturation: the same cycle (bound 1 cycle).
///   ft_stale    either sample older than ft_stale_s: the first cycle it is (bound 1 cycle after the age
///               passes ft_stale_s).
///   invalid_input a non-finite number anywhere in the input, or a direction (n_i, h_LR, h_g) whose
///               norm is outside [0.9, 1.1]: the same cycle; that cycle does not touch the filters.
///
/// Faults latch (libfranka errors.h shape): each keeps the time t_s of the cycle that first detected
/// it and stays active until reset(). The state machine reads faults() and breaks the loop.

#include <dualarm/control/robot_model.hpp>  // ConfigError
#include <dualarm/control/types.hpp>

#include <array>
#include <limits>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace dualarm::control {

enum class GraspFault : std::uint8_t {
  kSlip = 0,
  kCrush,
  kContactLost,
  kFtSaturation,
  kFtStale,
  kInvalidInput,     ///< addition: non-finite input or a non-unit direction
  kForceRegulation,  ///< the squeeze error stays beyond a bound (Fig. 21's overshoot failure)
  kCount,
};
inline constexpr std::size_t kNumGraspFaults = static_cast<std::size_t>(GraspFault::kCount);

/// "slip", "crush", "contact_lost", "ft_saturation", "ft_stale", "invalid_input", "force_regulation".
const char* to_string(GraspFault fault) noexcept;

/// Which sub-rule latched slip / crush first (telemetry and docs).
enum class SlipCause : std::uint8_t {
  kNone = 0,
  kSqueezeLoss,
  kFrictionRatio,
  kSupportDeficit,
  kRelativeMotion,
  kInertialDeficit,  ///< slip (e)
};
enum class CrushCause : std::uint8_t { kNone = 0, kForceLimit, kStiffness };
const char* to_string(SlipCause cause) noexcept;
const char* to_string(CrushCause cause) noexcept;

/// Fixed-size latched set (libfranka errors.h shape): each fault latches with the time it was first
/// detected and never un-latches until reset().
struct GraspFaults {
  std::array<bool, kNumGraspFaults> active{};          ///< indexed by GraspFault
  std::array<double, kNumGraspFaults> t_detected_s{};  ///< input t_s of the first detecting cycle [s]
  SlipCause slip_cause = SlipCause::kNone;
  CrushCause crush_cause = CrushCause::kNone;

  bool any() const noexcept;
  bool operator[](GraspFault fault) const noexcept { return active[static_cast<std::size_t>(fault)]; }
  double t_detected(GraspFault fault) const noexcept { return t_detected_s[static_cast<std::size_t>(fault)]; }
  void reset() noexcept;
};

inline constexpr int kMaxFilterSamples = 4;      ///< moving-average length limit
inline constexpr int kMaxSlipWindowCycles = 32;  ///< slip (d) window limit
inline constexpr int kMaxAccelCycles = 16;       ///< slip (e) second-difference span limit

/// Thresholds; defaults tuned for the Table I objects (0.17-1.34 kg, up to +0.9 kg of internal load)
/// at a 20 N squeeze and a 500 Hz cycle. Raise crush_limit_n with the setpoint (the paper squeezes
/// the Plastic Bucket at 60 N).
struct GraspMonitorParams {
  double period_s = 0.002;  ///< cycle period T [s]
  int filter_samples = 4;   ///< moving-average length for slip rules, 1..4 [samples]
  double mu_nominal = 0.8;  ///< friction coefficient of the rubber pads [-]
  // crush
  double crush_limit_n = 60.0;                    ///< squeeze limit per pad [N]; > contact_lost_n
  int crush_cycles = 2;                           ///< consecutive cycles above the limit [cycles]
  double stiffness_rise_ratio = 3.0;              ///< crush (b) when k > ratio x k_grasp [-], > 1
  double stiffness_window_m = 1e-4;               ///< closing per stiffness segment [m]
  double stiffness_window_max_s = 0.2;            ///< a segment taking longer is dropped [s]
  double stiffness_min_closing_speed_m_s = 5e-4;  ///< "the pads keep closing": faster than this [m/s]
  double stiffness_ref_fraction = 0.5;            ///< k_grasp from the first segment ending at mean f >= this
                                                  ///< x mean setpoint [-], in (0, 1]
  int stiffness_segments = 2;                     ///< consecutive stiff segments to latch [segments]
  // contact
  double contact_lost_n = 2.0;  ///< normal force floor while squeezing [N]
  int contact_lost_cycles = 3;  ///< consecutive cycles below the floor [cycles]
  // slip
  double squeeze_loss_fraction = 0.5;              ///< slip (a): f_i < fraction x setpoint_i [-], in (0, 1)
  double slip_ratio_fraction = 0.9;                ///< slip (b): r_i > fraction x mu_nominal [-], in (0, 1]
  double support_deficit_n = 2.0;                  ///< slip (c): D > this [N]
  int slip_window_cycles = 10;                     ///< slip (d) window [cycles], 2..32
  double slip_closing_m = 1e-4;                    ///< slip (d): closing over the window at least [m]
  double slip_rise_min_n = 0.06;                   ///< slip (d): mean squeeze rise over the window below [N]
  int slip_cycles = 3;                             ///< consecutive cycles for every slip sub-rule [cycles]
  double gravity_m_s2 = 9.81;                      ///< |g| [m/s^2]
  double balance_deficit_n = 0.2;                  ///< slip (e): threshold floor [N]
  double balance_deficit_fraction = 0.04;          ///< slip (e): threshold part proportional to W_ref [-], in [0, 1)
  int balance_accel_cycles = 5;                    ///< slip (e): second-difference span [cycles], 1..16
  double balance_ref_time_constant_s = 0.5;        ///< slip (e): the self-made reference weight drifts down [s]
  double balance_ref_rise_time_constant_s = 0.02;  ///< ... and follows a rising support [s]
  double balance_settle_s = 0.05;                  ///< slip (e) arms after |D_e| < threshold / 2 this long [s]
  double balance_lift_speed_m_s = 0.005;           ///< slip (e) watches while lifted or rising faster than this [m/s]
  // force regulation
  double regulation_error_n = 10.0;  ///< |f_i - f_i^d| beyond this ... [N]
  double regulation_s = 0.5;         ///< ... for this long latches force_regulation [s]
  double regulation_settle_s = 0.3;  ///< armed after the squeeze stays within 1 N this long [s]
  // sensor health
  double ft_stale_s = 0.01;  ///< maximum sample age [s], >= period_s
};

/// Checks every field (finite, positive, ranges above, crush_limit_n > contact_lost_n,
/// ft_stale_s >= period_s). Field names are "grasp_monitor.<field>". @return the first error, or nothing.
[[nodiscard]] std::optional<ConfigError> validate(const GraspMonitorParams& params);

/// One cycle of measurements and context.
struct GraspMonitorInput {
  double t_s = 0.0;                        ///< cycle time [s]
  Vector3d F_L_B = Vector3d::Zero();       ///< measured force of the left pad on the object [N]
  Vector3d F_R_B = Vector3d::Zero();       ///< measured force of the right pad on the object [N]
  Vector3d n_L_B = Vector3d::UnitX();      ///< left pad normal, into the object (unit)
  Vector3d n_R_B = -Vector3d::UnitX();     ///< right pad normal, into the object (unit)
  Vector3d h_LR_B = Vector3d::UnitX();     ///< unit vector left contact -> right contact
  Vector3d h_g_B = -Vector3d::UnitZ();     ///< unit gravity direction
  double f_L_setpoint_n = 0.0;             ///< squeeze setpoint of the left pad [N]
  double f_R_setpoint_n = 0.0;             ///< squeeze setpoint of the right pad [N]
  double weight_estimate_n = 0.0;          ///< |F_g| estimate, 0 before lift [N]
  bool lifted = false;                     ///< object carried by the pads (after lift-off), latched or not
  Vector3d p_object_B = Vector3d::Zero();  ///< object position from the pads' kinematics (eq. 12) [m]
  /// Time of the joint measurement p_object_B was computed from [s] (on the robot's clock; NaN:
  /// t_s).
  /// Slip (e) differentiates over these times and takes a position only when it is newer than the
  /// last one, so a held measurement (no new robot state this cycle) or two states arriving in one
  /// cycle, as on a real UDP link, make no spurious acceleration.
  double p_object_t_s = std::numeric_limits<double>::quiet_NaN();
  double pad_separation_m = 0.0;            ///< |p_TR - p_TL| from kinematics [m]
  double pad_closing_speed_m_s = 0.0;       ///< d/dt of the separation (negative when closing) [m/s]
  std::array<bool, 2> ft_saturated{};       ///< sensor status, [left, right]
  std::array<double, 2> ft_sample_age_s{};  ///< now - sample time, [left, right] [s]
  bool squeezing = false;                   ///< the squeeze controller is active (contact established)
};

/// What the monitor computed on the last cycle (telemetry).
struct GraspMonitorDiagnostics {
  std::array<double, 2> squeeze_n{};        ///< raw f_L, f_R [N]
  std::array<double, 2> squeeze_filt_n{};   ///< filtered f_L, f_R [N]
  std::array<double, 2> normal_n{};         ///< raw N_L, N_R [N]
  std::array<double, 2> slip_ratio{};       ///< filtered r_L, r_R (0 when N_i < contact_lost_n) [-]
  double support_n = 0.0;                   ///< filtered S [N]
  double support_deficit_n = 0.0;           ///< filtered D (0 unless lifted) [N]
  double stiffness_n_m = 0.0;               ///< last secant stiffness, 0 if none yet [N/m]
  double stiffness_grasp_n_m = 0.0;         ///< k_grasp, 0 until set [N/m]
  double window_closing_m = 0.0;            ///< slip (d): closing over the window [m]
  double window_rise_n = 0.0;               ///< slip (d): mean squeeze rise over the window [N]
  double accel_up_m_s2 = 0.0;               ///< slip (e): -h_g . a_O [m/s^2]
  double reference_weight_n = 0.0;          ///< slip (e): W_ref, 0 until lifted [N]
  double inertial_deficit_n = 0.0;          ///< slip (e): D_e (0 unless evaluated) [N]
  std::array<double, 2> squeeze_error_n{};  ///< filtered f_i - f_i^d [N]
};

/// The monitor: construct at start-up (validates, throws std::invalid_argument naming the field);
/// update() once per cycle.
class GraspMonitor {
 public:
  explicit GraspMonitor(const GraspMonitorParams& params);

  /// One cycle: evaluates every rule in the file comment and latches new faults into faults().
  /// @note Real-time safe: no allocation, no locks, no throw.
  void update(const GraspMonitorInput& in) noexcept;

  const GraspFaults& faults() const noexcept { return faults_; }
  const GraspMonitorDiagnostics& diagnostics() const noexcept { return diag_; }
  const GraspMonitorParams& params() const noexcept { return params_; }

  /// Clears the latched faults, the filters, the counters and k_grasp (a fresh grasp).
  /// @note Real-time safe.
  void reset() noexcept;

 private:
  void latch(GraspFault fault, double t_s) noexcept;

  GraspMonitorParams params_;
  GraspFaults faults_;
  GraspMonitorDiagnostics diag_;

  // Moving average of the pad forces.
  std::array<std::array<Vector3d, kMaxFilterSamples>, 2> force_ring_{};
  std::array<double, kMaxFilterSamples> sep_ring_{};
  int ring_next_ = 0;
  int ring_count_ = 0;

  // Consecutive-cycle counters.
  std::array<int, 2> crush_count_{};
  std::array<int, 2> contact_lost_count_{};
  std::array<int, 2> squeeze_loss_count_{};
  std::array<double, 2> squeeze_peak_{};  // filtered f_i peak since squeezing began
  std::array<int, 2> ratio_count_{};
  int deficit_count_ = 0;
  int relative_motion_count_ = 0;

  // Slip (e): object positions for the second difference, and the self-made reference weight.
  std::array<Vector3d, 2 * kMaxAccelCycles + 1> pos_hist_{};
  std::array<double, 2 * kMaxAccelCycles + 1> pos_t_hist_{};
  int pos_next_ = 0;
  int pos_count_ = 0;
  double self_weight_n_ = 0.0;
  bool self_weight_valid_ = false;
  int inertial_count_ = 0;
  bool balance_armed_ = false;
  int balance_settle_count_ = 0;

  // Force regulation.
  std::array<bool, 2> regulation_armed_{};
  std::array<int, 2> regulation_count_{};
  std::array<int, 2> regulation_settle_count_{};

  // Slip (d) window: separation and filtered mean squeeze, while squeezing.
  std::array<double, kMaxSlipWindowCycles + 1> sep_hist_{};
  std::array<double, kMaxSlipWindowCycles + 1> squeeze_hist_{};
  int hist_next_ = 0;
  int hist_count_ = 0;

  // Crush (b) stiffness segments.
  bool segment_active_ = false;
  double segment_sep_m_ = 0.0;
  double segment_f_n_ = 0.0;
  double segment_t_s_ = 0.0;
  bool prev_segment_valid_ = false;
  double prev_segment_sep_m_ = 0.0;
  double prev_segment_f_n_ = 0.0;
  double k_grasp_n_m_ = 0.0;  // 0: not yet measured
  int stiff_count_ = 0;
};

}  // namespace dualarm::control
