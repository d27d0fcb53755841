#pragma once
/// @file Visual servoing to the pre-grasp alignment (paper Sec. V.A, Figs. 17-18): from an estimate
/// of the object pose X_BO and the object's two contacts, the desired tool poses of both arms (each
/// pad facing its contact at a stand-off along the contact normal), and three potential fields that
/// act as task-space velocity corrections on top of the pose servo:
///   - object: a pad must not come closer than `object_min_m` to its contact plane,
///   - body:   no tool point inside a vertical cylinder around the torso axis,
///   - view:   the target tag of each arm's plane stays inside its wrist camera's field of view.
/// Each potential is rho = 1/2 s^2 with s how far inside its margin the point is (zero outside);
/// its correction is the velocity gamma s along the way out (-grad rho). docs/vision.md,
/// "Visual servoing".
///
/// Layout of the 12-vectors: [omega_L, v_L, omega_R, v_R] in B (types.hpp), v at the tool point.
/// servo_rhs() turns the pose error and the corrections into the right-hand side of
/// TaskSpaceController::solve(): qdot = -J_a^+ rhs, so a desired tool twist [omega; v] enters as
/// rhs -= [J_sigma omega; v].
///
/// Everything here is fixed-size and real-time safe: no allocation, no locks, no throw.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <cstdint>
#include <optional>

namespace dualarm::control {

/// One contact of the object, in O: the contact point and the surface's unit outward normal.
struct ServoContact {
  Vector3d p_O = Vector3d::Zero();
  Vector3d n_O = Vector3d::UnitY();
};

/// What the servo knows of the object (start-up data, from the object and tag-layout files).
struct ServoObject {
  std::array<ServoContact, kNumArms> contacts{};  ///< index = arm (0 the left pad's contact)
  std::array<Transform, kNumArms> X_OG_target{};  ///< each arm's target tag in O (the one its camera keeps in view)
  /// Per arm, the tool's x axis wanted in O (projected onto the pad plane): fixes the roll of the
  /// pad about its normal. Typically the home tool x axis for the object at identity orientation.
  std::array<Vector3d, kNumArms> x_hint_O{Vector3d::UnitX(), Vector3d::UnitX()};
};

struct VisualServoParams {
  double standoff_m = 0.025;  ///< pad to contact along the normal at alignment [m] (grasp gap 15 mm + 10 mm)
  // Object: feasible where the pad point's height over its contact plane d >= object_min_m.
  double object_min_m = 0.008;     ///< closest the pad point may come to its contact plane [m]
  double object_margin_m = 0.010;  ///< the potential starts this far before it [m]
  double gamma_object_1_s = 4.0;   ///< gain [1/s]
  // Body: a vertical cylinder of radius body_radius_m about the torso axis through body_axis_B.
  Vector3d body_axis_B = Vector3d::Zero();  ///< a point on the torso axis (z_B) [m]
  double body_radius_m = 0.25;              ///< [m]
  double body_margin_m = 0.08;              ///< [m]
  double gamma_body_1_s = 2.0;              ///< [1/s]
  // View: the target tag's direction within the camera's field of view, per image axis.
  double fov_inset_rad = 0.02;  ///< limit = half field of view minus this [rad]
  double fov_band_rad =
      0.04;  ///< the potential starts this far inside the limit [rad] (at alignment the SDA10 wrist camera sees the target ~25 deg off axis: the term must be off there)
  double gamma_fov_1_s = 3.0;  ///< [1/s]
};

/// Checks the parameters (finite, positive, margins >= 0). @return the first error, or nothing.
[[nodiscard]] std::optional<ConfigError> validate(const VisualServoParams& params);

/// The desired pre-grasp tool poses for an object at X_BO: p_T = p_C + standoff n, z_T = -n (the
/// pad faces its contact), x_T = the hint projected onto the pad plane (or any perpendicular axis
/// when the hint is along n). @note Real-time safe.
[[nodiscard]] TaskTarget desired_tool_poses(const Transform& X_BO, const ServoObject& object,
                                            double standoff_m) noexcept;

/// Object potential of one pad point: d = (p_T - p_C) . n; s = max(0, object_min + margin - d);
/// returns the correction velocity gamma s n (away from the contact). @note Real-time safe.
[[nodiscard]] Vector3d object_wall_velocity(const Vector3d& p_BT, const Vector3d& p_BC, const Vector3d& n_B,
                                            const VisualServoParams& params) noexcept;

/// Body potential of one point: r = horizontal distance from the torso axis; s = max(0, radius +
/// margin - r); returns gamma s along the horizontal radial direction (x_B if on the axis).
/// @note Real-time safe.
[[nodiscard]] Vector3d body_wall_velocity(const Vector3d& p_B, const VisualServoParams& params) noexcept;

/// The half fields of view of a camera [rad] along x_C and y_C (to the nearer image border).
[[nodiscard]] Eigen::Vector2d half_field_of_view(const CameraIntrinsics& K) noexcept;

/// View potential of one camera: the target at p_BG, seen from X_BC, has the angles
/// alpha_x = atan2(x, z), alpha_y = atan2(y, z) in C; per axis s = max(0, |alpha| - (half_fov -
/// inset - band)). Returns the camera's correction angular velocity in B that turns its optical
/// axis toward the target: omega_C = gamma [-sign(alpha_y) s_y, sign(alpha_x) s_x, 0]. A target
/// behind the camera (z <= 0) counts as at 90 deg. @note Real-time safe.
[[nodiscard]] Vector3d fov_angular_velocity(const Transform& X_BC, const Vector3d& p_BG,
                                            const Eigen::Vector2d& half_fov, const VisualServoParams& params) noexcept;

/// What servo_rhs() computed, for telemetry and tests.
struct ServoTerms {
  TaskTarget desired{};                      ///< the desired tool poses
  Vector12d error = Vector12d::Zero();       ///< pose error [sigma; p - p_d] per arm (unsaturated)
  Vector12d correction = Vector12d::Zero();  ///< potential twists [omega; v] per arm (sum of the three)
  std::array<double, kNumArms> pos_err_m{};
  std::array<double, kNumArms> rot_err_rad{};
  bool object_active = false, body_active = false, fov_active = false;
};

/// The pose servo with the three potentials as TaskSpaceController::solve() input: fills Ja (J with
/// the vector-quaternion representation Jacobians) and rhs = K sat(e) - [J_sigma omega; v]_corr.
/// `kin` is at the measured configuration (errors, camera and pad poses); `half_fov` per wrist
/// camera (control::half_field_of_view of each arm's intrinsics).
/// @note Real-time safe: no allocation, no locks, no throw.
void servo_rhs(const KinematicsData& kin, const Transform& X_BO_estimate, const ServoObject& object,
               const VisualServoParams& params, const std::array<Eigen::Vector2d, kNumArms>& half_fov,
               const Vector12d& gains, const Vector12d& error_limits, Matrix12x15d& Ja, Vector12d& rhs,
               ServoTerms& terms) noexcept;

/// The object pose from two contact planes seen at once (beyond the paper, which places the object
/// from one plane's tags): X_BO_roll's rotation turned by the smallest rotation that takes the
/// object's plane-to-plane vector R (p_OP1 - p_OP0) onto the measured p_BP1 - p_BP0, and the
/// position that puts the planes' midpoint where it was measured. Each wrist camera sees its
/// plane nearly face-on, so a plane's position error is mostly depth, along that vector, and its
/// lateral error is small; two planes ~0.3 m apart then give the two rotations across the squeeze
/// axis far better than one plane's normal (the roll about the axis stays X_BO_roll's). Returns
/// X_BO_roll unchanged if either vector is shorter than 1 mm or a number is not finite.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Transform two_plane_object_pose(const Transform& X_BO_roll, const Vector3d& p_BP0, const Vector3d& p_BP1,
                                              const Vector3d& p_OP0, const Vector3d& p_OP1) noexcept;

/// A static object's pose estimate from a stream of camera measurements: the first accepted
/// measurement is taken as it is, later ones are blended in with weight `alpha` (position linearly,
/// rotation by quaternion slerp). Fixed size. @note Real-time safe.
class ObjectPoseFilter {
 public:
  explicit ObjectPoseFilter(double alpha = 0.3) noexcept : alpha_(alpha) {}
  void update(const Transform& X_BO_measured) noexcept;
  [[nodiscard]] bool valid() const noexcept { return count_ > 0; }
  [[nodiscard]] const Transform& estimate() const noexcept { return X_BO_; }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }

 private:
  double alpha_;
  Transform X_BO_{};
  std::uint64_t count_ = 0;
};

}  // namespace dualarm::control
