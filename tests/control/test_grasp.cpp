// Rigid two-pad grasp invariants (control/grasp.hpp), on seeded random poses:
//  - the object pose estimate (eq. 12) is exact for a rigid grasp and the mean when the arms disagree;
//  - G and G^T are power-dual and agree with the rigid-body formulas;
//  - the object-frame error (eq. 10) is zero at the target, is G^T of a small displacement twist to
//    first order (and the per-tool error TaskSpaceController would compute for X_BO_d X_OT);
//  - neither the object error nor the correction error (eq. 13) has a relative component along h_LR;
//  - the closed-chain joint-limit coupling (eq. 11) moves the two tools as one rigid body.
#include <dualarm/control/grasp.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace dualarm::control {
namespace {

Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond quat(n(rng), n(rng), n(rng), n(rng));
  quat.normalize();
  return quat.toRotationMatrix();
}

Vector3d random_vector(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vector3d(u(rng), u(rng), u(rng));
}

Transform random_transform(std::mt19937_64& rng, double scale) {
  return Transform{random_rotation(rng), random_vector(rng, scale)};
}

Matrix3d exp_so3(const Vector3d& w) {
  const double a = w.norm();
  if (a == 0.0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// A grasp: object at X_BO, pads on either side of it at +-half_width along the object's y axis,
// each with a random orientation.
struct Scene {
  Transform X_BO;
  std::array<Transform, kNumArms> X_OT;  // tools in the object frame
  std::array<Transform, kNumArms> X_BT;
};

Scene random_scene(std::mt19937_64& rng) {
  Scene s;
  s.X_BO = random_transform(rng, 0.6);
  const Vector3d off = random_vector(rng, 0.03);
  s.X_OT[0] = Transform{random_rotation(rng), Vector3d(0.0, -0.12, 0.0) + off};
  s.X_OT[1] = Transform{random_rotation(rng), Vector3d(0.0, 0.12, 0.0) + off};
  for (std::size_t i = 0; i < 2; ++i) s.X_BT[i] = s.X_BO * s.X_OT[i];
  return s;
}

void expect_transform_near(const Transform& a, const Transform& b, double tol) {
  EXPECT_LT((a.R - b.R).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((a.p - b.p).cwiseAbs().maxCoeff(), tol);
}

TEST(Grasp, EstimateRecoversTheObjectPoseOfARigidGrasp) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 500; ++trial) {
    Scene s = random_scene(rng);
    const GraspOffsets g = capture_grasp(s.X_BT[0], s.X_BT[1], s.X_BO);
    expect_transform_near(estimate_object_pose(s.X_BT, g), s.X_BO, 1e-12);
    // Move the whole closed chain rigidly: the estimate follows exactly.
    const Transform X_BO2 = random_transform(rng, 0.6);
    std::array<Transform, kNumArms> X_BT2{X_BO2 * s.X_OT[0], X_BO2 * s.X_OT[1]};
    expect_transform_near(estimate_object_pose(X_BT2, g), X_BO2, 1e-12);
    expect_transform_near(object_pose_from_arm(X_BT2, g, Arm::kRight), X_BO2, 1e-12);
  }
}

TEST(Grasp, EstimateIsTheMeanWhenTheArmsDisagree) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 500; ++trial) {
    Scene s = random_scene(rng);
    const GraspOffsets g = capture_grasp(s.X_BT[0], s.X_BT[1], s.X_BO);
    // The right pad slips: a rotation of up to ~0.6 rad and a few cm.
    std::array<Transform, kNumArms> X_BT = s.X_BT;
    X_BT[1] = Transform{exp_so3(random_vector(rng, 0.35)), random_vector(rng, 0.05)} * X_BT[1];
    const Transform XL = object_pose_from_arm(X_BT, g, Arm::kLeft);
    const Transform XR = object_pose_from_arm(X_BT, g, Arm::kRight);
    const Transform X = estimate_object_pose(X_BT, g);
    EXPECT_LT((X.p - 0.5 * (XL.p + XR.p)).norm(), 1e-12);
    const Eigen::Quaterniond mid = Eigen::Quaterniond(XL.R).slerp(0.5, Eigen::Quaterniond(XR.R));
    EXPECT_LT((X.R - mid.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-10);
    // Half-way: equally far from both, and the two halves add up.
    const double aL = rotation_angle_between(X.R, XL.R), aR = rotation_angle_between(X.R, XR.R);
    EXPECT_NEAR(aL, aR, 1e-7);
    EXPECT_NEAR(aL + aR, rotation_angle_between(XL.R, XR.R), 1e-7);
    EXPECT_LT((X.R.transpose() * X.R - Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Grasp, GraspMatrixIsPowerDualAndRigidBody) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    const Scene s = random_scene(rng);
    const Vector3d pO = s.X_BO.p;
    const Matrix12x6d Gt = grasp_matrix_transpose(s.X_BT, pO);
    const Matrix6x12d G = grasp_matrix(s.X_BT, pO);
    Vector6d V;
    V << random_vector(rng, 1.0), random_vector(rng, 1.0);
    Vector12d w;
    for (int i = 0; i < 12; i += 3) w.segment<3>(i) = random_vector(rng, 10.0);
    EXPECT_NEAR(w.dot(Gt * V), (G * w).dot(V), 1e-10);
    // G^T: the tool point velocities of a rigid body.
    const Vector12d Vt = Gt * V;
    for (Arm arm : kArms) {
      const int r = task_row(arm);
      const Vector3d rr = s.X_BT[static_cast<std::size_t>(arm_index(arm))].p - pO;
      EXPECT_LT((Vt.segment<3>(r) - V.head<3>()).norm(), 1e-14);
      EXPECT_LT((Vt.segment<3>(r + 3) - (V.tail<3>() + V.head<3>().cross(rr))).norm(), 1e-12);
    }
    // G: the net force and the moment about the object origin.
    const Vector6d W = G * w;
    Vector3d tau = Vector3d::Zero(), f = Vector3d::Zero();
    for (Arm arm : kArms) {
      const int r = task_row(arm);
      const Vector3d rr = s.X_BT[static_cast<std::size_t>(arm_index(arm))].p - pO;
      tau += w.segment<3>(r) + rr.cross(w.segment<3>(r + 3));
      f += w.segment<3>(r + 3);
    }
    EXPECT_LT((W.head<3>() - tau).norm(), 1e-12);
    EXPECT_LT((W.tail<3>() - f).norm(), 1e-12);
    // Pure squeeze wrenches (equal and opposite forces along the line through the pads) are internal.
    const Vector3d h = squeeze_axis(s.X_BT);
    Vector12d squeeze = Vector12d::Zero();
    squeeze.segment<3>(3) = 17.0 * h;
    squeeze.segment<3>(9) = -17.0 * h;
    EXPECT_LT((G * squeeze).norm(), 1e-12);
  }
}

TEST(Grasp, ObjectTaskErrorIsZeroAtTheTarget) {
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const Scene s = random_scene(rng);
    EXPECT_LT(object_task_error(s.X_BO, s.X_BO, s.X_BT).norm(), 1e-14);
  }
}

TEST(Grasp, ObjectTaskErrorIsGTransposeOfASmallTwistToFirstOrder) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const Scene s = random_scene(rng);
    const Transform X_d = s.X_BO;
    Vector6d xi;
    xi << random_vector(rng, 1.0), random_vector(rng, 0.3);
    double prev = 0.0;
    for (double eps : {1e-3, 1e-4}) {
      // The object (and the tools with it) displaced from the target by the twist eps xi.
      const Transform X_hat{exp_so3(eps * xi.head<3>()) * X_d.R, X_d.p + eps * xi.tail<3>()};
      const std::array<Transform, kNumArms> X_BT{X_hat * s.X_OT[0], X_hat * s.X_OT[1]};
      const Vector12d e = object_task_error(X_hat, X_d, X_BT);
      const Vector12d Gt_xi = grasp_matrix_transpose(X_BT, X_hat.p) * (eps * xi);
      double dev = 0.0;
      for (Arm arm : kArms) {
        const int r = task_row(arm);
        dev = std::max(dev, (e.segment<3>(r + 3) - Gt_xi.segment<3>(r + 3)).norm());
        // Rotation rows: the vector quaternion, half the rotation vector.
        dev = std::max(dev, (e.segment<3>(r) - 0.5 * Gt_xi.segment<3>(r)).norm());
        // And the per-tool error TaskSpaceController would compute for the targets X_BO_d X_OT_i.
        const Transform X_Td = X_d * s.X_OT[static_cast<std::size_t>(arm_index(arm))];
        const Transform& X_T = X_BT[static_cast<std::size_t>(arm_index(arm))];
        Vector3d sig;
        double eta = 1.0;
        vector_quaternion(X_T.R * X_Td.R.transpose(), sig, eta);
        EXPECT_LT((e.segment<3>(r) - sig).norm(), 1e-12);  // identical rotation rows
        dev = std::max(dev, (e.segment<3>(r + 3) - (X_T.p - X_Td.p)).norm());
      }
      EXPECT_LT(dev, 5.0 * eps * eps) << "eps " << eps;
      if (prev > 0.0) {
        EXPECT_LT(dev, prev * 0.05);
      }  // second-order: 10x smaller eps, ~100x smaller
      prev = dev;
    }
  }
}

// Relative motion of the pads along the squeeze axis: [0; -h; 0; +h].
Vector12d relative_squeeze_direction(const Vector3d& h) {
  Vector12d d = Vector12d::Zero();
  d.segment<3>(3) = -h;
  d.segment<3>(9) = h;
  return d;
}

TEST(Grasp, ErrorsHaveNoRelativeComponentAlongTheSqueezeAxis) {
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 500; ++trial) {
    const Scene s = random_scene(rng);
    const GraspOffsets g = capture_grasp(s.X_BT[0], s.X_BT[1], s.X_BO);
    // Large errors, not only small ones.
    const Transform X_d{random_rotation(rng), s.X_BO.p + random_vector(rng, 0.3)};
    std::array<Transform, kNumArms> X_BT = s.X_BT;
    X_BT[0] = Transform{exp_so3(random_vector(rng, 0.2)), random_vector(rng, 0.03)} * X_BT[0];  // slip
    const Vector3d h = squeeze_axis(X_BT);
    const Vector12d d = relative_squeeze_direction(h);
    const Transform X_hat = estimate_object_pose(X_BT, g);
    const Vector12d e = object_task_error(X_hat, X_d, X_BT);
    EXPECT_LT(std::abs(e.dot(d)), 1e-12 * (1.0 + e.norm()));
    const Vector12d ec = correction_error(X_BT, g, X_hat, h);
    EXPECT_LT(std::abs(ec.dot(d)), 1e-12);
    EXPECT_LT(std::abs(ec.segment<3>(3).dot(h)), 1e-12);
    EXPECT_LT(std::abs(ec.segment<3>(9).dot(h)), 1e-12);
    // The translation part of the correction is antisymmetric (eq. 12 is the mean) and not trivial.
    EXPECT_LT((ec.segment<3>(3) + ec.segment<3>(9)).norm(), 1e-12);
    EXPECT_GT(ec.norm(), 1e-4);
  }
}

TEST(Grasp, CorrectionErrorIsZeroForARigidGraspAndPointsAtTheSlip) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Scene s = random_scene(rng);
    const GraspOffsets g = capture_grasp(s.X_BT[0], s.X_BT[1], s.X_BO);
    const Vector3d h = squeeze_axis(s.X_BT);
    EXPECT_LT(correction_error(s.X_BT, g, estimate_object_pose(s.X_BT, g), h).norm(), 1e-12);
    // The left pad rolls about the squeeze axis by a small angle: its rotation error is half of that
    // roll (the estimate sits half-way), about h; the right one's the opposite.
    std::array<Transform, kNumArms> X_BT = s.X_BT;
    const double roll = 0.05;
    const Matrix3d Rr = exp_so3(roll * h);
    X_BT[0].R = Rr * X_BT[0].R;
    const Vector12d ec = correction_error(X_BT, g, estimate_object_pose(X_BT, g), h);
    EXPECT_NEAR(ec.segment<3>(0).dot(h), std::sin(roll / 4.0), 1e-9);  // sigma = sin(theta/2) k, theta = roll/2
    EXPECT_NEAR(ec.segment<3>(6).dot(h), -std::sin(roll / 4.0), 1e-9);
  }
}

TEST(Grasp, CoupledJointPotentialMovesTheClosedChainRigidly) {
  static const DualArmModel model(sda10_params());
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  const Vector3d d = kin.X_BT[1].p - kin.X_BT[0].p;
  auto transport = [](const Vector6d& t, const Vector3d& r) {
    Vector6d o;
    o << t.head<3>(), t.tail<3>() + t.head<3>().cross(r);
    return o;
  };
  EXPECT_EQ(coupled_joint_potential(Vector15d::Zero(), kin.J, kin.X_BT).norm(), 0.0);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    // Repulsion on one arm only (trial parity picks which), then on random joints of both.
    Vector15d grad = Vector15d::Zero();
    const int which = trial % 3;
    for (int j = 1; j <= kArmJoints; ++j) {
      if (which == 0) grad[joint_index(Arm::kLeft, j)] = n(rng);
      if (which == 1) grad[joint_index(Arm::kRight, j)] = n(rng);
    }
    if (which == 2)
      for (int i = 0; i < kNumJoints; ++i) grad[i] = n(rng);
    const Vector15d psi = coupled_joint_potential(grad, kin.J, kin.X_BT);
    const Vector12d t0 = kin.J * grad;
    const Vector12d t = kin.J * psi;
    const double scale = t0.norm();
    // Rigid: the right tool's twist is the left one's carried across the grasp.
    EXPECT_LT((t.segment<6>(6) - transport(t.segment<6>(0), d)).norm(), 1e-3 * scale) << "trial " << trial;
    // The affected arm keeps its own repulsion; the other arm follows it.
    if (which == 0) {
      EXPECT_LT((t.segment<6>(0) - t0.segment<6>(0)).norm(), 1e-3 * scale);
      EXPECT_EQ((psi - grad).head<1 + kArmJoints>().norm(), 0.0);  // torso and left joints untouched
      EXPECT_GT((psi - grad).segment<kArmJoints>(joint_index(Arm::kRight, 1)).norm(), 0.0);
    }
    if (which == 1) {
      EXPECT_LT((t.segment<6>(6) - t0.segment<6>(6)).norm(), 1e-3 * scale);
    }
    // Without coupling the chain would be pulled apart.
    if (which != 2) {
      EXPECT_GT((t0.segment<6>(6) - transport(t0.segment<6>(0), d)).norm(), 0.1 * scale);
    }
    // Symmetric under swapping the roles of the arms: linear, and psi(-g) = -psi(g).
    EXPECT_LT((coupled_joint_potential(-grad, kin.J, kin.X_BT) + psi).norm(), 1e-12 * (1.0 + psi.norm()));
  }
}

}  // namespace
}  // namespace dualarm::control

namespace dualarm::control {
namespace {

// The saturated object task asks a rigid motion of the two tools: their relative velocity is
// omega x (p_R - p_L), so it never changes their distance (it cannot open or crush the grasp),
// even with large, saturated errors.
TEST(GraspRigidTask, SaturatedObjectTaskPreservesThePadDistance) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d e_max;
  e_max << 0.06, 0.06, 0.06, 0.04, 0.04, 0.04;
  for (int trial = 0; trial < 200; ++trial) {
    Transform X_BO{Eigen::AngleAxisd(u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix(),
                   Vector3d(0.5, 0.0, 1.0) + 0.1 * Vector3d(u(rng), u(rng), u(rng))};
    Transform X_d{
        Eigen::AngleAxisd(1.5 * u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix() * X_BO.R,
        X_BO.p + 0.3 * Vector3d(u(rng), u(rng), u(rng))};
    std::array<Transform, kNumArms> X_BT;
    X_BT[0].p = X_BO * Vector3d(0.0, 0.18, 0.0);
    X_BT[1].p = X_BO * Vector3d(0.0, -0.18, 0.0);
    const ObjectTaskRhs t = rigid_object_task_rhs(X_BO, X_d, X_BT, 1.6, 1.2, e_max);
    const Vector3d v_L = -t.rhs.segment<3>(3), v_R = -t.rhs.segment<3>(9);
    const Vector3d d = X_BT[1].p - X_BT[0].p;
    EXPECT_NEAR((v_R - v_L).dot(d), 0.0, 1e-12) << "trial " << trial;
    EXPECT_EQ((t.rhs.segment<3>(0) - t.rhs.segment<3>(6)).norm(), 0.0);        // one rotation for both
    EXPECT_LE(t.rhs.segment<3>(0).cwiseAbs().maxCoeff(), 1.6 * 0.06 + 1e-15);  // saturated
  }
}

// The same task mapped through another configuration (the commanded one, a dead time ahead of the
// measured one): the error is still the measured object's, but the motion is rigid about the MAP
// configuration's lever arms, so it keeps that configuration's pad distance, where the robot will
// execute it. Mapped through the measured configuration instead, the same object rate changes the
// distance between the commanded pads at first order in the lag angle.
TEST(GraspRigidTask, MappedThroughTheCommandedConfigurationKeepsItsPadDistance) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d e_max;
  e_max << 0.06, 0.06, 0.06, 0.04, 0.04, 0.04;
  double worst_measured_map = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const Transform X_BO{Eigen::AngleAxisd(u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix(),
                         Vector3d(0.5, 0.0, 1.0) + 0.1 * Vector3d(u(rng), u(rng), u(rng))};
    const Transform X_d{
        Eigen::AngleAxisd(1.5 * u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix() * X_BO.R,
        X_BO.p + 0.3 * Vector3d(u(rng), u(rng), u(rng))};
    // The commanded object: turned 0.03 rad (a 0.2 s lag at 0.15 rad/s) and shifted 5 mm ahead.
    const Transform X_BO_cmd{
        Eigen::AngleAxisd(0.03, Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix() * X_BO.R,
        X_BO.p + 0.005 * Vector3d(u(rng), u(rng), u(rng)).normalized()};
    std::array<Transform, kNumArms> X_BT, X_BT_cmd;
    X_BT[0].p = X_BO * Vector3d(0.0, 0.18, 0.0);
    X_BT[1].p = X_BO * Vector3d(0.0, -0.18, 0.0);
    X_BT_cmd[0].p = X_BO_cmd * Vector3d(0.0, 0.18, 0.0);
    X_BT_cmd[1].p = X_BO_cmd * Vector3d(0.0, -0.18, 0.0);
    const Vector3d d_cmd = X_BT_cmd[1].p - X_BT_cmd[0].p;

    const ObjectTaskRhs t = rigid_object_task_rhs(X_BO, X_d, X_BT_cmd, X_BO_cmd.p, 1.6, 1.2, e_max);
    const Vector3d v_L = -t.rhs.segment<3>(3), v_R = -t.rhs.segment<3>(9);
    EXPECT_NEAR((v_R - v_L).dot(d_cmd), 0.0, 1e-12) << "trial " << trial;
    // The error (and so the rotation rows) is the measured object's, whatever the map.
    const ObjectTaskRhs t_meas = rigid_object_task_rhs(X_BO, X_d, X_BT, 1.6, 1.2, e_max);
    EXPECT_EQ(t.error, t_meas.error);
    EXPECT_EQ(t.rhs.segment<3>(0), t_meas.rhs.segment<3>(0));
    // The measured configuration's map, applied at the commanded pads, opens or closes them.
    const Vector3d w_L = -t_meas.rhs.segment<3>(3), w_R = -t_meas.rhs.segment<3>(9);
    const double omega = t_meas.rhs.segment<3>(0).norm();
    if (omega > 0.05) worst_measured_map = std::max(worst_measured_map, std::abs((w_R - w_L).dot(d_cmd.normalized())));
    // The 6-argument form is the map through the measured configuration.
    const ObjectTaskRhs t_same = rigid_object_task_rhs(X_BO, X_d, X_BT, X_BO.p, 1.6, 1.2, e_max);
    EXPECT_EQ(t_same.rhs, t_meas.rhs);
  }
  EXPECT_GT(worst_measured_map, 1e-4);  // m/s: the effect the commanded map removes
}

}  // namespace
}  // namespace dualarm::control
