#pragma once
/// @file Task-space control of both tools (paper Sec. V, eqs. 2-4): vector-quaternion orientation
/// error with its representation Jacobian, damped least squares with adaptive damping, per-component
/// error saturation, joint velocity and position limits, and artificial potential fields (joint-limit
/// penalty and task-space virtual walls).
///
/// The law, per cycle of period dt:
///   e      = [sigma(R_L R_dL^T); p_L - p_dL; sigma(R_R R_dR^T); p_R - p_dR]      (eqs. 2, 10 layout)
///   e_sat  = clamp(e, -e_max, e_max) per component                       (constant-velocity ramp)
///   J_a    = V J,  V = diag(J_sigma_L, I, J_sigma_R, I),  J_sigma = 1/2 (eta I - [eps]x)
///   beta   = beta_max (1 - (s_min / s_0)^2) if s_min < s_0, else 0       (adaptive damping, s_min
///            the smallest singular value of J_a)
///   J_a^+  = J_a^T (J_a J_a^T + beta I)^-1                                  (eq. 3)
///   qdot   = -J_a^+ (K e_sat + gamma_p [0; grad rho_p]) - gamma_q grad rho_q   (eq. 4; the wall
///            term has no rotation rows, so J_a^+ and J^+ differ on it only through the damping)
/// then qdot is scaled uniformly so that no joint exceeds its velocity limit, the increment
/// dq = qdot dt is clipped so that the commanded joint positions stay inside the position limits,
/// and the part of dq that would carry a commanded tool point through a virtual wall is removed.
///
/// Limits and walls act on the commanded configuration q_cmd (the measured angles plus every increment
/// still in flight through the robot's dead time), the position the robot is going to; the task
/// error uses the measured configuration, as in the paper.

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/status.hpp>
#include <dualarm/control/types.hpp>

#include <Eigen/Cholesky>

#include <cstdint>
#include <numbers>
#include <optional>

namespace dualarm::control {

/// A virtual wall for one or both tool points: the feasible side is where (p - c) . n <= 0
/// (n points into the forbidden region). Its potential is rho = 1/2 max(0, (p - c) . n + margin)^2.
struct VirtualWall {
  Vector3d c_B = Vector3d::Zero();   ///< a point on the wall, base frame [m]
  Vector3d n_B = Vector3d::UnitZ();  ///< unit normal pointing into the forbidden side
  double margin_m = 0.03;            ///< the potential starts this far before the wall [m]
  bool left = true;                  ///< applies to the left tool point
  bool right = true;                 ///< applies to the right tool point
};

inline constexpr int kMaxWalls = 8;

/// How the joint-limit repulsion acts while the tools hold an object (solve(..., closed_chain)).
enum class ClosedChainLimits : std::uint8_t {
  /// Beyond the paper (the default): the repulsion projected into the null space of the task,
  /// (I - J_a^+ J_a) grad rho_q with eq. 3's damped J_a^+, so it uses the arms' redundancy and does
  /// not move the tools (to first order; exactly as the damping vanishes). A descent direction of
  /// rho_q (the projector is symmetric positive semi-definite). Where the task itself drives a joint
  /// into its margin the repulsion gives way and the position box holds the limit.
  kNullSpace = 0,
  /// Eq. 11 (coupled_joint_potential): each arm's repulsion carried across the grasp as a rigid
  /// motion of both tools. It moves the held object: in `--scenario pick` it pushed the two widest
  /// objects 2.4 cm off their last waypoint and onto the table (docs/grasping.md).
  kCoupled,
};

/// Parameters of TaskSpaceController; defaults are the ones `dualarm sim` uses.
struct TaskControlParams {
  double period_s = 0.002;             ///< cycle period [s]
  double gain_rotation_1_s = 1.6;      ///< K on the vector-quaternion error [1/s]
  double gain_position_1_s = 1.2;      ///< K on the position error [1/s]
  double error_max_rotation = 0.06;    ///< saturation per component (vector quaternion)
  double error_max_position_m = 0.04;  ///< saturation per component [m]
  double damping_max = 0.02;           ///< beta_max [same units as J J^T]
  double singular_threshold = 0.08;    ///< s_0: damping starts below this s_min
  double joint_velocity_limit_rad_s = 20.0 * std::numbers::pi / 180.0;    ///< paper: 20 deg/s
  double joint_limit_margin_rad = 10.0 * std::numbers::pi / 180.0;        ///< rho_q starts this far inside
  double gamma_q_1_s = 2.0;                                               ///< joint-limit potential gain [1/s]
  double gamma_p_1_s = 2.0;                                               ///< wall potential gain [1/s]
  ClosedChainLimits closed_chain_limits = ClosedChainLimits::kNullSpace;  ///< joint limits while holding
  std::array<VirtualWall, kMaxWalls> walls{};                             ///< the first `num_walls` are active
  int num_walls = 0;
};

/// Checks every field (finite, positive gains, velocity limit within the robot's own limits, unit
/// wall normals...). @return the first error, or nothing.
[[nodiscard]] std::optional<ConfigError> validate(const TaskControlParams& params, const DualArmModel& model);

/// The desired tool poses X_BT for both arms.
struct TaskTarget {
  std::array<Transform, kNumArms> X_BT{};
};

/// Everything one step produced, kept for telemetry.
struct TaskControlOutput {
  Vector15d dq_rad = Vector15d::Zero();      ///< increments for the next period [rad]
  Vector15d qdot_rad_s = Vector15d::Zero();  ///< joint velocity before limits [rad/s]
  Vector12d error = Vector12d::Zero();       ///< e: [sigma_L; e_pL; sigma_R; e_pR] (unsaturated)
  double sigma_min = 0.0;                    ///< smallest singular value of J_a (estimate)
  double damping = 0.0;                      ///< beta used this cycle
  double velocity_scale = 1.0;               ///< < 1 when the joint velocity limit was active
  bool position_limited = false;             ///< a joint position limit clipped dq
  bool wall_limited = false;                 ///< a wall removed part of dq
};

/// Position error [m] and rotation angle error [rad] of one arm from a TaskControlOutput-style
/// error or from poses.
[[nodiscard]] double rotation_angle_between(const Matrix3d& R_a, const Matrix3d& R_b) noexcept;

/// Vector part of the unit quaternion (with non-negative scalar part) of R; and its scalar part.
/// @note Real-time safe.
void vector_quaternion(const Matrix3d& R, Vector3d& eps, double& eta) noexcept;

/// Representation Jacobian of the vector quaternion for a spatial angular velocity:
/// d(eps)/dt = J_sigma omega, J_sigma = 1/2 (eta I - [eps]x). @note Real-time safe.
[[nodiscard]] Matrix3d vector_quaternion_jacobian(const Vector3d& eps, double eta) noexcept;

/// The joint-limit penalty rho_q and its gradient: per joint 1/2 d^2 where d is how far q is past
/// (lower + margin) or (upper - margin). @note Real-time safe.
double joint_limit_potential(const DualArmModel& model, double margin_rad, const Vector15d& q,
                             Vector15d& gradient) noexcept;

/// The task-space controller. Construct at start-up (validates, may throw std::invalid_argument);
/// step() runs on the cycle.
class TaskSpaceController {
 public:
  TaskSpaceController(const DualArmModel& model, const TaskControlParams& params);

  /// One control step.
  /// @param kin       kinematics at the measured configuration (poses and J at the tool points)
  /// @param q_cmd     commanded configuration: measured plus increments in flight [rad]
  /// @param kin_cmd   kinematics at q_cmd (for walls)
  /// @param target    desired tool poses
  /// @param out       results; out.dq_rad is zero unless the status is kOk
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] Status step(const KinematicsData& kin, const Vector15d& q_cmd, const KinematicsData& kin_cmd,
                            const TaskTarget& target, TaskControlOutput& out) noexcept;

  /// The solve behind step(), for callers that build their own task: qdot = -J_a^+ (rhs + wall
  /// terms) - gamma_q grad rho_q, then the velocity, wall and position limits as in step().
  /// @param Ja  J with the representation Jacobians applied to its rotation rows
  /// @param rhs K e-like 12-vector in J_a's row space: minus the desired task velocity
  /// @param closed_chain the tools hold an object: the joint-limit repulsion acts as
  ///        params().closed_chain_limits says (null space of the task, or eq. 11's coupling)
  ///        instead of on each arm alone
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] Status solve(const KinematicsData& kin, const Vector15d& q_cmd, const KinematicsData& kin_cmd,
                             const Matrix12x15d& Ja, const Vector12d& rhs, TaskControlOutput& out,
                             bool closed_chain = false) noexcept;

  /// Gains and saturation limits per task row, [rot L, pos L, rot R, pos R].
  const Vector12d& gains() const noexcept { return gain_; }
  const Vector12d& error_limits() const noexcept { return error_max_; }

  const TaskControlParams& params() const noexcept { return params_; }

 private:
  const DualArmModel& model_;
  TaskControlParams params_;
  Vector12d gain_;
  Vector12d error_max_;
  Vector15d joint_velocity_limit_;
  // Workspace, sized at compile time.
  Matrix12x15d Ja_;
  Matrix12d A_;
  Eigen::LLT<Matrix12d> llt_;
  Eigen::LDLT<Matrix12d> ldlt_;
  Vector12d v_min_;  // warm start of the inverse iteration for the smallest eigenvector of A
};

}  // namespace dualarm::control
