#pragma once
/// @file Fixed sizes, index conventions and rigid transforms shared by all of dualarm.
///
/// Joint order (as in the paper, eq. 1): q = [torso, left 1..7, right 1..7].
/// Task order (rows of the 12x15 Jacobian): [omega_L, v_L, omega_R, v_R], all in the base frame B,
/// linear velocity taken at the tool point.
/// Frames (Drake monogram notation): B base, F flange, T tool (contact pad), C camera.
/// X_BT is the pose of T in B; p_BT_B the position of T from B expressed in B.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace dualarm::control {

inline constexpr int kNumJoints = 15;   ///< torso + 2 x 7
inline constexpr int kArmJoints = 7;    ///< joints per arm
inline constexpr int kChainJoints = 8;  ///< torso + one arm
inline constexpr int kTaskDim = 12;     ///< 2 x (omega, v)
inline constexpr int kNumArms = 2;

using Vector3d = Eigen::Vector3d;
using Matrix3d = Eigen::Matrix3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector12d = Eigen::Matrix<double, kTaskDim, 1>;
using Vector15d = Eigen::Matrix<double, kNumJoints, 1>;
using Matrix12d = Eigen::Matrix<double, kTaskDim, kTaskDim>;
using Matrix12x15d = Eigen::Matrix<double, kTaskDim, kNumJoints>;
using Matrix15x12d = Eigen::Matrix<double, kNumJoints, kTaskDim>;
using Matrix15d = Eigen::Matrix<double, kNumJoints, kNumJoints>;

enum class Arm : std::uint8_t { kLeft = 0, kRight = 1 };
inline constexpr std::array<Arm, 2> kArms{Arm::kLeft, Arm::kRight};

constexpr int arm_index(Arm arm) noexcept { return static_cast<int>(arm); }
constexpr const char* arm_name(Arm arm) noexcept { return arm == Arm::kLeft ? "left" : "right"; }

/// Index in q of joint `j` (0 = torso, 1..7 = arm joints S,L,E,U,R,B,T) of the chain of `arm`.
constexpr int joint_index(Arm arm, int j) noexcept { return j == 0 ? 0 : 1 + arm_index(arm) * kArmJoints + (j - 1); }

/// First row of an arm's block in a 12-vector task quantity: [omega(3), v(3)].
constexpr int task_row(Arm arm) noexcept { return 6 * arm_index(arm); }

/// The cross-product matrix [v]x, so that [v]x w = v x w. @note Real-time safe.
inline Matrix3d skew(const Vector3d& v) noexcept {
  Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

/// A rigid transform X_AB: orientation R_AB and position p_AB_A of frame B in frame A.
struct Transform {
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();

  static Transform identity() noexcept { return {}; }
  Transform operator*(const Transform& X_BC) const noexcept { return {R * X_BC.R, R * X_BC.p + p}; }
  Vector3d operator*(const Vector3d& p_BQ_B) const noexcept { return R * p_BQ_B + p; }
  Transform inverse() const noexcept { return {R.transpose(), -(R.transpose() * p)}; }
};

}  // namespace dualarm::control
