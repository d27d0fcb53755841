#pragma once
/// @file The constant dual-arm robot model: a product-of-exponentials description (paper Sec. V,
/// Fig. 5) of a torso joint and two 7-joint arms, with limits, tools and camera mounts.
///
/// Every joint i is described at the zero configuration q = 0 by its unit axis h_i and one point
/// p_i on that axis, both in the base frame B. The flange pose at q = 0 is X_BF0 per arm.
/// Then X_BF(q) = exp(h_1^ q_1) ... exp(h_8^ q_8) X_BF0 along each 8-joint chain (torso + arm).
/// docs/robot-model.md states the built-in SDA10's numbers and conventions.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <optional>
#include <string>

namespace dualarm::control {

/// One revolute joint at q = 0. Units: m, rad, rad/s.
struct JointParams {
  std::string name;                  ///< e.g. "torso", "left_s"
  Vector3d h_B = Vector3d::UnitZ();  ///< unit axis of rotation in B at q = 0
  Vector3d p_B = Vector3d::Zero();   ///< a point on the axis in B at q = 0 [m]
  double lower_rad = -3.14;          ///< position limit, lower [rad]
  double upper_rad = 3.14;           ///< position limit, upper [rad]
  double velocity_max_rad_s = 1.0;   ///< velocity limit of the robot's own controller [rad/s]
};

/// Everything that defines a robot; plain data, filled from the built-in default or a YAML file
/// and checked once by validate().
struct RobotModelParams {
  std::string name = "unnamed";
  std::array<JointParams, kNumJoints> joints{};  ///< order [torso, left 1..7, right 1..7]
  std::array<Transform, kNumArms> X_BF0{};       ///< flange pose at q = 0, per arm
  std::array<Transform, kNumArms> X_FT{};        ///< tool (contact pad centre) in the flange frame
  std::array<Transform, kNumArms> X_FC{};        ///< camera (optical frame: z forward, x right,
                                                 ///< y down) in the flange frame
  /// Each wrist camera's pinhole intrinsics and distortion (camera.hpp conventions).
  std::array<CameraIntrinsics, kNumArms> camera_intrinsics{default_wrist_camera(), default_wrist_camera()};
  Vector15d q_home = Vector15d::Zero();  ///< home configuration [rad]
};

/// A rejected configuration: which field and why. `field` is a dotted path such as
/// "joints[3].h" or "tools.left.rotation".
struct ConfigError {
  std::string field;
  std::string message;
};

/// Checks a parameter set: unit axes (|h| = 1 within 1e-6), finite numbers, ordered limits
/// (lower < upper), positive velocity limits, proper rotations (orthonormal, det +1 within 1e-6),
/// home configuration inside the limits, camera intrinsics with an image of 16..8192 px a side,
/// positive finite focal lengths, the principal point inside the image and finite distortion.
/// @return the first error found, or nothing when the set is valid.
[[nodiscard]] std::optional<ConfigError> validate(const RobotModelParams& params);

/// The built-in Motoman SDA10 (docs/robot-model.md): Yaskawa's axis convention as published in
/// ROS-Industrial's motoman_sda10f_support, with the link lengths of the SDA10.
[[nodiscard]] RobotModelParams sda10_params();

/// The constant model read by kinematics and control. Construction validates the parameters and
/// throws std::invalid_argument naming the field; everything afterwards is read-only.
class DualArmModel {
 public:
  explicit DualArmModel(const RobotModelParams& params);

  const std::string& name() const noexcept { return name_; }
  const Vector3d& h_B(int i) const noexcept { return h_B_[static_cast<std::size_t>(i)]; }
  const Vector3d& p_B(int i) const noexcept { return p_B_[static_cast<std::size_t>(i)]; }
  const Vector15d& lower_rad() const noexcept { return lower_rad_; }
  const Vector15d& upper_rad() const noexcept { return upper_rad_; }
  const Vector15d& velocity_max_rad_s() const noexcept { return velocity_max_rad_s_; }
  const Transform& X_BF0(Arm arm) const noexcept { return X_BF0_[static_cast<std::size_t>(arm_index(arm))]; }
  const Transform& X_FT(Arm arm) const noexcept { return X_FT_[static_cast<std::size_t>(arm_index(arm))]; }
  const Transform& X_FC(Arm arm) const noexcept { return X_FC_[static_cast<std::size_t>(arm_index(arm))]; }
  const CameraIntrinsics& camera_intrinsics(Arm arm) const noexcept {
    return params_.camera_intrinsics[static_cast<std::size_t>(arm_index(arm))];
  }
  const Vector15d& q_home() const noexcept { return q_home_; }
  const std::string& joint_name(int i) const noexcept { return joint_names_[static_cast<std::size_t>(i)]; }
  const RobotModelParams& params() const noexcept { return params_; }

 private:
  RobotModelParams params_;
  std::string name_;
  std::array<Vector3d, kNumJoints> h_B_{};
  std::array<Vector3d, kNumJoints> p_B_{};
  std::array<std::string, kNumJoints> joint_names_{};
  Vector15d lower_rad_;
  Vector15d upper_rad_;
  Vector15d velocity_max_rad_s_;
  std::array<Transform, kNumArms> X_BF0_{};
  std::array<Transform, kNumArms> X_FT_{};
  std::array<Transform, kNumArms> X_FC_{};
  Vector15d q_home_;
};

}  // namespace dualarm::control
