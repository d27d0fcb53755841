// Gravity and the squeeze-gain cap (grasp_settings.hpp).
#include <dualarm/config/grasp_settings.hpp>

#include <algorithm>

namespace dualarm::config {

double squeeze_gain_m_s_n(const GraspSettings& settings, const ObjectParams& object, double setpoint_n,
                          double gain_m_s_n) noexcept {
  if (!settings.auto_squeeze_gain || !object.stiffness) return gain_m_s_n;
  const StiffnessCurve& curve = *object.stiffness;
  double x = 0.0;
  while (x < 0.05 && curve.force_n(x) < setpoint_n) x += 1e-5;
  const double k = std::max(1.0, curve.stiffness_n_m(x));
  return std::min(gain_m_s_n, settings.squeeze_loop_gain_1_s / k);
}

double data_sheet_weight_n(const ObjectParams& object, const control::Vector3d& g_B) noexcept {
  const double g = g_B.norm();
  return composite_inertia(object).mass_kg * g + (object.sliding_mass ? object.sliding_mass->mass_kg * g : 0.0);
}

}  // namespace dualarm::config
