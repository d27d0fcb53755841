// Kinematics invariants: FK at q = 0 against the model's own joint points, mirror symmetry of the
// SDA10, and the Jacobian against finite-differenced forward kinematics.
#include <dualarm/control/kinematics.hpp>

#include <gtest/gtest.h>

#include <random>

namespace dualarm::control {
namespace {

Vector15d random_q(const DualArmModel& model, std::mt19937_64& rng, double fraction = 0.9) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vector15d q;
  for (int i = 0; i < kNumJoints; ++i) {
    const double lo = model.lower_rad()[i], hi = model.upper_rad()[i];
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo) * fraction;
    q[i] = mid - half + 2.0 * half * u(rng);
  }
  return q;
}

// The rotation vector of R_a R_b^T (small for nearby rotations).
Vector3d rotation_difference(const Matrix3d& Ra, const Matrix3d& Rb) {
  const Eigen::AngleAxisd aa(Ra * Rb.transpose());
  return aa.angle() * aa.axis();
}

TEST(Kinematics, ZeroConfigurationGivesModelJointPointsAndFlange) {
  const DualArmModel model(sda10_params());
  KinematicsData data;
  forward_kinematics(model, Vector15d::Zero(), data);
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    for (int j = 0; j < kChainJoints; ++j) {
      const int i = joint_index(arm, j);
      EXPECT_LT((data.h_B[a][static_cast<std::size_t>(j)] - model.h_B(i)).norm(), 1e-15);
      EXPECT_LT((data.p_B[a][static_cast<std::size_t>(j)] - model.p_B(i)).norm(), 1e-15);
    }
    EXPECT_LT((data.X_BF[a].p - model.X_BF0(arm).p).norm(), 1e-15);
    EXPECT_LT((data.X_BF[a].R - model.X_BF0(arm).R).norm(), 1e-15);
    EXPECT_LT((data.X_BT[a].p - (model.X_BF0(arm) * model.X_FT(arm)).p).norm(), 1e-15);
  }
  // The SDA10's published geometry: shoulders at (0.1, +-0.265, 1.2); flange 0.875 m further out.
  EXPECT_NEAR(model.p_B(joint_index(Arm::kLeft, 1)).y(), 0.265, 1e-12);
  EXPECT_NEAR(data.X_BF[0].p.y(), 0.265 + 0.36 + 0.36 + 0.155, 1e-12);
  EXPECT_NEAR(data.X_BF[1].p.y(), -(0.265 + 0.36 + 0.36 + 0.155), 1e-12);
}

TEST(Kinematics, SingleJointRotationMovesFlangeAboutItsAxis) {
  const DualArmModel model(sda10_params());
  KinematicsData d0, d1;
  forward_kinematics(model, Vector15d::Zero(), d0);
  for (int i = 0; i < kNumJoints; ++i) {
    Vector15d q = Vector15d::Zero();
    q[i] = 0.7;
    forward_kinematics(model, q, d1);
    const Arm arm = (i == 0 || i <= kArmJoints) ? Arm::kLeft : Arm::kRight;
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const Matrix3d R = rotation_about(model.h_B(i), 0.7);
    const Vector3d expected = model.p_B(i) + R * (d0.X_BF[a].p - model.p_B(i));
    EXPECT_LT((d1.X_BF[a].p - expected).norm(), 1e-12) << "joint " << i;
    EXPECT_LT((d1.X_BF[a].R - R * d0.X_BF[a].R).norm(), 1e-12) << "joint " << i;
  }
}

TEST(Kinematics, LeftRightMirrorSymmetry) {
  // Mirror M = diag(1, -1, 1) through the x-z plane: FK_right(-t, q) = M FK_left(t, q) M.
  const DualArmModel model(sda10_params());
  const Matrix3d M = Eigen::Vector3d(1, -1, 1).asDiagonal();
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector15d q = random_q(model, rng);
    Vector15d qm = q;
    qm[0] = -q[0];
    for (int j = 1; j <= kArmJoints; ++j) qm[joint_index(Arm::kRight, j)] = q[joint_index(Arm::kLeft, j)];
    KinematicsData dl, dr;
    forward_kinematics(model, q, dl);
    forward_kinematics(model, qm, dr);
    for (const auto& [XL, XR] :
         {std::pair{dl.X_BF[0], dr.X_BF[1]}, std::pair{dl.X_BT[0], dr.X_BT[1]}, std::pair{dl.X_BC[0], dr.X_BC[1]}}) {
      EXPECT_LT((XR.p - M * XL.p).norm(), 1e-12);
      EXPECT_LT((XR.R - M * XL.R * M).norm(), 1e-12);
    }
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  const DualArmModel model(sda10_params());
  std::mt19937_64 rng(42);
  for (const JacobianPoint point : {JacobianPoint::kTool, JacobianPoint::kFlange}) {
    for (int trial = 0; trial < 100; ++trial) {
      const Vector15d q = random_q(model, rng);
      KinematicsData d, dp, dm;
      forward_kinematics(model, q, d, point);
      const double h = 1e-6;
      Matrix12x15d J_fd;
      for (int i = 0; i < kNumJoints; ++i) {
        Vector15d qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        forward_kinematics(model, qp, dp, point);
        forward_kinematics(model, qm, dm, point);
        for (Arm arm : kArms) {
          const auto a = static_cast<std::size_t>(arm_index(arm));
          const auto& Xp = point == JacobianPoint::kTool ? dp.X_BT[a] : dp.X_BF[a];
          const auto& Xm = point == JacobianPoint::kTool ? dm.X_BT[a] : dm.X_BF[a];
          J_fd.block<3, 1>(task_row(arm), i) = rotation_difference(Xp.R, Xm.R) / (2 * h);
          J_fd.block<3, 1>(task_row(arm) + 3, i) = (Xp.p - Xm.p) / (2 * h);
        }
      }
      EXPECT_LE((d.J - J_fd).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
    }
  }
}

TEST(Kinematics, ArmColumnsDoNotReachTheOtherArm) {
  const DualArmModel model(sda10_params());
  std::mt19937_64 rng(3);
  KinematicsData d;
  forward_kinematics(model, random_q(model, rng), d);
  EXPECT_EQ((d.J.block<6, 7>(task_row(Arm::kRight), 1).cwiseAbs().maxCoeff()), 0.0);
  EXPECT_EQ((d.J.block<6, 7>(task_row(Arm::kLeft), 8).cwiseAbs().maxCoeff()), 0.0);
  EXPECT_GT((d.J.block<6, 1>(task_row(Arm::kLeft), 0).norm()), 0.0);
  EXPECT_GT((d.J.block<6, 1>(task_row(Arm::kRight), 0).norm()), 0.0);
}

TEST(Kinematics, HomePoseHasPadsFacingEachOtherAwayFromSingularity) {
  const DualArmModel model(sda10_params());
  KinematicsData d;
  forward_kinematics(model, model.q_home(), d);
  const Vector3d zL = d.X_BT[0].R.col(2), zR = d.X_BT[1].R.col(2);
  EXPECT_LT((zL - Vector3d(0, -1, 0)).norm(), 5e-3);  // left pad faces the right arm
  EXPECT_LT((zR - Vector3d(0, 1, 0)).norm(), 5e-3);
  EXPECT_GT(d.X_BT[0].p.x(), 0.4);  // in front of the robot
  EXPECT_NEAR((d.X_BT[0].p - d.X_BT[1].p).norm(), 0.40, 0.005);
  EXPECT_LT(d.p_B[0][4].z(), model.p_B(1).z());  // elbow below the shoulder
  Eigen::JacobiSVD<Matrix12x15d> svd(d.J);
  EXPECT_GT(svd.singularValues().minCoeff(), 0.15);
}

}  // namespace
}  // namespace dualarm::control
