#include <dualarm/control/grasp.hpp>
#include <dualarm/control/task_control.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <cstddef>

namespace dualarm::control {
namespace {

// Twist transport from a point to another one r further: [omega; v + omega x r].
Vector6d transport(const Vector6d& t, const Vector3d& r) noexcept {
  Vector6d out;
  out.head<3>() = t.head<3>();
  out.tail<3>() = t.tail<3>() + t.head<3>().cross(r);
  return out;
}

constexpr std::size_t kL = 0;
constexpr std::size_t kR = 1;

}  // namespace

GraspOffsets capture_grasp(const Transform& X_BT_L, const Transform& X_BT_R, const Transform& X_BO_estimate) noexcept {
  GraspOffsets g;
  g.X_TO[kL] = X_BT_L.inverse() * X_BO_estimate;
  g.X_TO[kR] = X_BT_R.inverse() * X_BO_estimate;
  return g;
}

Transform object_pose_from_arm(const std::array<Transform, kNumArms>& X_BT, const GraspOffsets& grasp,
                               Arm arm) noexcept {
  const auto a = static_cast<std::size_t>(arm_index(arm));
  return X_BT[a] * grasp.X_TO[a];
}

Transform estimate_object_pose(const std::array<Transform, kNumArms>& X_BT, const GraspOffsets& grasp) noexcept {
  const Transform XL = object_pose_from_arm(X_BT, grasp, Arm::kLeft);
  const Transform XR = object_pose_from_arm(X_BT, grasp, Arm::kRight);
  Eigen::Quaterniond qL(XL.R);
  Eigen::Quaterniond qR(XR.R);
  if (qL.coeffs().dot(qR.coeffs()) < 0.0) qR.coeffs() = -qR.coeffs();
  Eigen::Quaterniond q;
  q.coeffs() = qL.coeffs() + qR.coeffs();  // |sum|^2 = 2 + 2|qL.qR| >= 2: never degenerate
  q.normalize();
  Transform X;
  X.R = q.toRotationMatrix();
  X.p = 0.5 * (XL.p + XR.p);
  return X;
}

Vector3d squeeze_axis(const std::array<Transform, kNumArms>& X_BT) noexcept {
  const Vector3d d = X_BT[kR].p - X_BT[kL].p;
  const double n = d.norm();
  return n > 1e-12 ? Vector3d(d / n) : Vector3d(Vector3d::UnitX());
}

Matrix12x6d grasp_matrix_transpose(const std::array<Transform, kNumArms>& X_BT, const Vector3d& p_BO) noexcept {
  Matrix12x6d Gt = Matrix12x6d::Zero();
  for (Arm arm : kArms) {
    const int r = task_row(arm);
    const Vector3d rr = X_BT[static_cast<std::size_t>(arm_index(arm))].p - p_BO;
    Gt.block<3, 3>(r, 0).setIdentity();
    Gt.block<3, 3>(r + 3, 0) = -skew(rr);  // v_T = v_O + omega x r = v_O - [r]x omega
    Gt.block<3, 3>(r + 3, 3).setIdentity();
  }
  return Gt;
}

Matrix6x12d grasp_matrix(const std::array<Transform, kNumArms>& X_BT, const Vector3d& p_BO) noexcept {
  return grasp_matrix_transpose(X_BT, p_BO).transpose();
}

Vector12d object_task_error(const Transform& X_BO_hat, const Transform& X_BO_desired,
                            const std::array<Transform, kNumArms>& X_BT) noexcept {
  Vector3d sigma;
  double eta = 1.0;
  vector_quaternion(X_BO_hat.R * X_BO_desired.R.transpose(), sigma, eta);
  const Vector3d phi = (2.0 / std::max(eta, 0.1)) * sigma;
  const Vector3d e_pO = X_BO_hat.p - X_BO_desired.p;
  Vector12d e;
  for (Arm arm : kArms) {
    const int r = task_row(arm);
    e.segment<3>(r) = sigma;
    e.segment<3>(r + 3) = e_pO + phi.cross(X_BT[static_cast<std::size_t>(arm_index(arm))].p - X_BO_hat.p);
  }
  return e;
}

Vector12d correction_error(const std::array<Transform, kNumArms>& X_BT, const GraspOffsets& grasp,
                           const Transform& X_BO_hat, const Vector3d& h_LR) noexcept {
  Vector12d e;
  for (Arm arm : kArms) {
    const int r = task_row(arm);
    const Transform Xi = object_pose_from_arm(X_BT, grasp, arm);
    Vector3d sigma;
    double eta = 1.0;
    vector_quaternion(Xi.R * X_BO_hat.R.transpose(), sigma, eta);
    const Vector3d ep = Xi.p - X_BO_hat.p;
    e.segment<3>(r) = sigma;
    e.segment<3>(r + 3) = ep - h_LR * h_LR.dot(ep);
  }
  return e;
}

Vector15d coupled_joint_potential(const Vector15d& grad_rho_q, const Matrix12x15d& J,
                                  const std::array<Transform, kNumArms>& X_BT, double damping) noexcept {
  Vector15d psi = grad_rho_q;
  if (grad_rho_q.isZero(0.0)) return psi;
  const Vector3d d = X_BT[kR].p - X_BT[kL].p;  // p_TR - p_TL
  const double beta = std::max(damping, 1e-12);
  for (Arm a : kArms) {
    const Arm b = a == Arm::kLeft ? Arm::kRight : Arm::kLeft;  // the arm that follows a
    const int ca = joint_index(a, 1), cb = joint_index(b, 1);
    // Tool twist of arm a from its own arm joints (the torso moves both tools rigidly already).
    const Vector6d t_a = J.block<6, kArmJoints>(task_row(a), ca) * grad_rho_q.segment<kArmJoints>(ca);
    const Vector6d t_b = transport(t_a, a == Arm::kLeft ? d : Vector3d(-d));
    // Arm b realizes it with its own joints: DLS on its 6x7 block.
    const Eigen::Matrix<double, 6, kArmJoints> Jb = J.block<6, kArmJoints>(task_row(b), cb);
    Eigen::Matrix<double, 6, 6> A;
    A.noalias() = Jb * Jb.transpose();
    A.diagonal().array() += beta;
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
    psi.segment<kArmJoints>(cb).noalias() += Jb.transpose() * llt.solve(t_b);
  }
  return psi.allFinite() ? psi : grad_rho_q;
}

ObjectTaskRhs rigid_object_task_rhs(const Transform& X_BO_hat, const Transform& X_BO_desired,
                                    const std::array<Transform, kNumArms>& X_BT, double k_r, double k_p,
                                    const Vector6d& e_max) noexcept {
  return rigid_object_task_rhs(X_BO_hat, X_BO_desired, X_BT, X_BO_hat.p, k_r, k_p, e_max);
}

ObjectTaskRhs rigid_object_task_rhs(const Transform& X_BO_hat, const Transform& X_BO_desired,
                                    const std::array<Transform, kNumArms>& X_BT_map, const Vector3d& p_BO_map,
                                    double k_r, double k_p, const Vector6d& e_max) noexcept {
  ObjectTaskRhs out;
  vector_quaternion(X_BO_hat.R * X_BO_desired.R.transpose(), out.sigma, out.eta);
  const Vector3d e_p = X_BO_hat.p - X_BO_desired.p;
  const Vector3d sigma_sat = out.sigma.cwiseMax(-e_max.head<3>()).cwiseMin(e_max.head<3>());
  const Vector3d e_p_sat = e_p.cwiseMax(-e_max.tail<3>()).cwiseMin(e_max.tail<3>());
  const Vector3d omega = vector_quaternion_jacobian(out.sigma, out.eta).lu().solve(-k_r * sigma_sat);
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const int r = task_row(arm);
    out.error.segment<3>(r) = out.sigma;
    out.error.segment<3>(r + 3) = e_p;
    out.rhs.segment<3>(r) = k_r * sigma_sat;
    out.rhs.segment<3>(r + 3) = k_p * e_p_sat - omega.cross(X_BT_map[a].p - p_BO_map);
  }
  return out;
}

}  // namespace dualarm::control
