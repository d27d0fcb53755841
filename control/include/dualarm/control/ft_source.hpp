#pragma once
/// @file The F/T seam: what the cycle sees of the two wrist force/torque sensors. The RDT/CAN
/// drivers (drivers/) and the simulated sensors (hostsim/) implement it.

#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/types.hpp>

#include <cstdint>

namespace dualarm::control {

/// One sample of one sensor. The wrench is what the sensor reports: [torque; force] applied to its
/// tool side (pad, adapter, and whatever the pad touches), about the sensor origin S, in S.
struct FtMeasurement {
  Vector6d wrench_S = Vector6d::Zero();  ///< [N m; N]
  std::int64_t t_ns = 0;                 ///< sample time on the sensor's clock [ns]
  std::uint32_t sequence = 0;            ///< sensor sequence number
  bool saturated = false;                ///< any gauge at its limit
};

/// Both wrist sensors. Non-blocking: each read returns the latest sample.
class FtSource {
 public:
  virtual ~FtSource() = default;
  /// Latest sample of the sensor on `arm`. kNoData when none arrived since the last read (`out`
  /// keeps the previous one). @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] virtual LinkStatus read(Arm arm, FtMeasurement& out) noexcept = 0;
};

/// The tool below a sensor: mass and centre of mass, for gravity compensation.
struct ToolLoad {
  double mass_kg = 0.0;
  Vector3d p_SCm_S = Vector3d::Zero();  ///< tool centre of mass from S, in S [m]
};

/// The force the pad exerts ON the object, in B, from a sensor sample: remove the tool's weight
/// and change sign and frame. @param R_BS sensor orientation in B. @param g_B gravity [m/s^2].
/// @note Real-time safe.
[[nodiscard]] inline Vector3d pad_force_on_object_B(const FtMeasurement& m, const Matrix3d& R_BS, const ToolLoad& tool,
                                                    const Vector3d& g_B) noexcept {
  // Sensor force = force of the object on the pad + tool weight (both on the tool side).
  const Vector3d f_object_on_pad_B = R_BS * m.wrench_S.tail<3>() - tool.mass_kg * g_B;
  return -f_object_on_pad_B;
}

}  // namespace dualarm::control
