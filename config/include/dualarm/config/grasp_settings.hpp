#pragma once
/// @file The grasp's settings that come from the cell and the object's data sheet rather than from
/// the controller's tuning: gravity in the base frame, the squeeze loop's gain cap from the
/// object's stiffness curve, and the object's data-sheet weight (for the crush limit).
/// Start-up only (once per object); nothing here runs on the cycle.

#include <dualarm/config/object.hpp>
#include <dualarm/control/types.hpp>

namespace dualarm::config {

/// Standard gravity [m/s^2]: the cell's, and the default of the simulator's plant.
inline constexpr double kStandardGravity_m_s2 = 9.81;

/// Cell and object settings of a grasp. Units in the names.
struct GraspSettings {
  control::Vector3d g_B{0.0, 0.0, -kStandardGravity_m_s2};  ///< gravity in the base frame B [m/s^2]
  /// Largest squeeze loop gain zeta K_f k at the set-point [1/s] (the robot's 100-150 ms dead
  /// time bounds it), with k the object's contact stiffness there.
  double squeeze_loop_gain_1_s = 12.0;
  bool auto_squeeze_gain = true;  ///< cap K_f from the object's stiffness curve (else keep it)
};

/// The squeeze gain K_f [m/(s N)] for `object`: with settings.auto_squeeze_gain,
/// min(gain_m_s_n, squeeze_loop_gain_1_s / k), k = max(1 N/m, dF/dx) of the object's stiffness
/// curve at the first penetration x (searched in 10 um steps up to 5 cm) where F(x) reaches
/// `setpoint_n`; so a rigid cooler gets a lower K_f than a soft ball. Without it, gain_m_s_n.
/// Uses the data sheet as an operator would (beyond the paper, which switched to open loop for
/// the cooler). Without a stiffness curve in the data sheet, gain_m_s_n unchanged.
/// @pre object passes validate().
[[nodiscard]] double squeeze_gain_m_s_n(const GraspSettings& settings, const ObjectParams& object, double setpoint_n,
                                        double gain_m_s_n) noexcept;

/// The object's data-sheet weight [N]: (composite_inertia(object).mass_kg + the sliding mass, if
/// any) * |g_B|.
[[nodiscard]] double data_sheet_weight_n(const ObjectParams& object, const control::Vector3d& g_B) noexcept;

}  // namespace dualarm::config
