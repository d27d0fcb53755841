#pragma once
/// @file The rigid two-pad grasp (paper Sec. V.B, eqs. 10-14): grasp offsets, the object pose
/// estimate, the grasp matrix, the object-frame task error, the per-arm correction error and the
/// closed-chain coupling of the joint-limit potential. docs/force-control.md has the derivations.
///
/// Frames: B base, T_L / T_R the tool (pad) frames, O the object. X_TO is the object in a tool frame,
/// constant while the grasp holds. Twists and wrenches are in B, stacked [omega; v] and
/// [torque; force]; a tool twist has v at the tool point, a pad wrench has its torque about the pad
/// point, the object twist / wrench refer to the object origin p_BO. 12-vectors follow the task
/// layout [omega_L, v_L, omega_R, v_R] (types.hpp).
///
/// Transport of a twist from point a to point b: [omega; v_b] = X(r) [omega; v_a] with
///   X(r) = [[I, 0], [-[r]x, I]],  r = p_b - p_a   (v_b = v_a + omega x r),  X(r) X(-r) = I.
/// G^T stacks X(p_Ti - p_O) per arm; G = (G^T)^T maps pad wrenches to the object wrench:
///   [tau_O; f_O] = sum_i [tau_i + (p_Ti - p_O) x f_i; f_i].

#include <dualarm/control/types.hpp>

#include <array>

namespace dualarm::control {

using Matrix12x6d = Eigen::Matrix<double, 12, 6>;
using Matrix6x12d = Eigen::Matrix<double, 6, 12>;

/// The object frame in each tool frame, captured at the grasp (eq. 12's constant offsets).
struct GraspOffsets {
  std::array<Transform, kNumArms> X_TO{};
};

/// X_TO_i = X_BT_i^-1 X_BO for the current tool poses and an estimate of the object pose (from
/// vision, or the tool midpoint). @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] GraspOffsets capture_grasp(const Transform& X_BT_L, const Transform& X_BT_R,
                                         const Transform& X_BO_estimate) noexcept;

/// The object pose implied by arm i alone: X_BT_i X_TO_i. @note Real-time safe.
[[nodiscard]] Transform object_pose_from_arm(const std::array<Transform, kNumArms>& X_BT, const GraspOffsets& grasp,
                                             Arm arm) noexcept;

/// Eq. 12: p_O = 1/2 (p_L' + p_R'), q_O = normalize(q_L' + s q_R') with X_i' = X_BT_i X_TO_i and
/// s = sign(q_L' . q_R') (the two quaternions brought into the same hemisphere), i.e. the rotation
/// half-way between the two implied orientations (slerp at 1/2). Exact for a rigid grasp.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Transform estimate_object_pose(const std::array<Transform, kNumArms>& X_BT,
                                             const GraspOffsets& grasp) noexcept;

/// Unit squeeze axis h_LR = (p_TR - p_TL) / |p_TR - p_TL| (the x axis of B if the pads coincide).
/// @note Real-time safe.
[[nodiscard]] Vector3d squeeze_axis(const std::array<Transform, kNumArms>& X_BT) noexcept;

/// G^T: object twist [omega; v_O] -> tool twists [omega; v_O + omega x (p_Ti - p_O)] per arm.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Matrix12x6d grasp_matrix_transpose(const std::array<Transform, kNumArms>& X_BT,
                                                 const Vector3d& p_BO) noexcept;

/// G: pad wrenches [tau_L; f_L; tau_R; f_R] (torque about each pad point) -> object wrench
/// [tau_O; f_O] about p_BO. Power-dual to G^T: w . (G^T V) = (G w) . V.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Matrix6x12d grasp_matrix(const std::array<Transform, kNumArms>& X_BT, const Vector3d& p_BO) noexcept;

/// Eq. 10, the object-frame task error mapped to the two tools, in the controller's layout
/// [sigma_L; e_pL; sigma_R; e_pR]:
///   sigma_O = sigma(R_hat R_d^T)  (vector quaternion, eta >= 0),  e_pO = p_hat - p_d
///   phi     = 2 sigma_O / max(eta_O, 0.1)           (first-order rotation vector, = 2 tan(theta/2) k)
///   sigma_i = sigma_O                                (a rigidly held tool turns with the object)
///   e_pi    = e_pO + phi x (p_Ti - p_hat)            (G^T [phi; e_pO], position rows)
/// To first order this is the error TaskSpaceController computes for the tool targets
/// X_BO_d X_TO_i, and it is exactly orthogonal in the position rows to relative motion along
/// h_LR ([-h; +h]) when h_LR is the axis through the two tool points: the object task cannot fight
/// the squeeze. @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Vector12d object_task_error(const Transform& X_BO_hat, const Transform& X_BO_desired,
                                          const std::array<Transform, kNumArms>& X_BT) noexcept;

/// The object task of eq. 10 as a DLS right-hand side, saturated on the OBJECT error and mapped
/// rigidly to the tools (what the grasp cycle uses; object_task_error() is the unsaturated map):
///   sigma_O, eta = vector quaternion of R_hat R_d^T,  e_pO = p_hat - p_d
///   omega  = J_sigma(sigma_O, eta)^-1 (-k_r sat(sigma_O))       (the commanded object rate)
///   rhs_i  = [k_r sat(sigma_O);  k_p sat(e_pO) - omega x (p_Ti - p_hat)]
/// so that qdot = -J_a^+ rhs moves both tools as one rigid body even while saturated (saturating
/// the mapped tool errors instead turns them at one rate and translates them at another, opening or
/// crushing the grasp). `e_max` holds the per-row limits [rot; pos] (TaskSpaceController layout).
/// Also returns the unsaturated error (layout [sigma_O; e_pO] per arm) and sigma_O, eta for V.
/// @note Real-time safe: no allocation, no locks, no throw.
struct ObjectTaskRhs {
  Vector12d rhs = Vector12d::Zero();
  Vector12d error = Vector12d::Zero();
  Vector3d sigma = Vector3d::Zero();
  double eta = 1.0;
};
[[nodiscard]] ObjectTaskRhs rigid_object_task_rhs(const Transform& X_BO_hat, const Transform& X_BO_desired,
                                                  const std::array<Transform, kNumArms>& X_BT, double k_r, double k_p,
                                                  const Vector6d& e_max) noexcept;

/// As above, with the error taken from X_BO_hat but the object rate carried to the tools about
/// the lever arms p_Ti - p_BO of another configuration (X_BT_map, p_BO_map): the commanded one.
/// The robot executes an increment where its commanded configuration will be, a dead time
/// (100-150 ms) after the measured one; mapping a turn of the object through the measured, lagging
/// lever arms turns each tool's velocity by the lag angle, which has opposite radial parts on the
/// two pads and opens or closes the grasp (docs/force-control.md: 12 N swings on the rigid cooler).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] ObjectTaskRhs rigid_object_task_rhs(const Transform& X_BO_hat, const Transform& X_BO_desired,
                                                  const std::array<Transform, kNumArms>& X_BT_map,
                                                  const Vector3d& p_BO_map, double k_r, double k_p,
                                                  const Vector6d& e_max) noexcept;

/// Eq. 13, per arm, how far the object implied by that arm is from the consensus estimate:
///   e_pi = (X_BT_i X_TO_i).p - p_hat,  minus its component along h_LR
///   e_Ri = sigma(R_i R_hat^T),  R_i = R_BT_i R_TO_i
/// in the layout [e_RL; e_pL; e_RR; e_pR]. Departures from the paper's text: (1) the rotation is
/// sigma(R_i R_hat^T) (current minus target, the same sense as e_p and eq. 2) where the text reads
/// sigma(R_hat R_i^T); (2) the component along h_LR is removed from e_p, otherwise a pad slipping
/// along the axis would be corrected by moving the pads apart / together, against the squeeze loop.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Vector12d correction_error(const std::array<Transform, kNumArms>& X_BT, const GraspOffsets& grasp,
                                         const Transform& X_BO_hat, const Vector3d& h_LR) noexcept;

/// The closed-chain coupling of eq. 11 applied to the joint-limit repulsion. Interpretation: the
/// repulsion on arm a's own joints moves its tool by t_a = J_a grad_a (J_a the 6x7 block of the arm
/// joints, task space); H = [[I, X(p_TL - p_TR)], [X(p_TR - p_TL), I]] (the paper's
/// [[I, G_LR^T], [G_RL^T, I]]) carries it across the rigid grasp to the other arm b, which realizes
/// the carried twist with its own joints:
///   psi   = grad_rho_q,  then for a in {L, R}:  psi_b += J_b^+ X(p_Tb - p_Ta) t_a,
///   J_b^+ = J_b^T (J_b J_b^T + damping I)^-1.
/// The torso entry is left alone: a torso motion already moves both tools as one rigid body. So
/// J psi = H J grad_rho_q (up to the damping) and the two tools move as one rigid body,
/// t_R = X(p_TR - p_TL) t_L exactly since X(r) X(-r) = I, instead of one arm's repulsion pulling
/// the closed chain apart while the other stays put; the repelled arm's own joints keep exactly
/// their repulsion. Use it where TaskSpaceController uses grad_rho_q: qdot -= gamma_q psi.
/// Zero gradient gives zero. @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] Vector15d coupled_joint_potential(const Vector15d& grad_rho_q, const Matrix12x15d& J,
                                                const std::array<Transform, kNumArms>& X_BT,
                                                double damping = 1e-6) noexcept;

}  // namespace dualarm::control
