// Visual servoing (control/visual_servo.hpp): the desired poses face their contacts at the
// stand-off; each potential pushes the right way and only inside its margin; the view term turns
// the camera so that the target comes back into the field of view; and the whole servo (pose
// servo + potentials through TaskSpaceController::solve) converges kinematically to the desired
// poses from an observation pose.
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/control/visual_servo.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace dualarm::control {
namespace {

const DualArmModel& servo_sda10() {
  static const DualArmModel model(sda10_params());
  return model;
}

Matrix3d servo_random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

ServoObject box_like() {
  ServoObject o;
  o.contacts[0] = {Vector3d(0.0, 0.17, 0.02), Vector3d::UnitY()};
  o.contacts[1] = {Vector3d(0.0, -0.17, 0.02), -Vector3d::UnitY()};
  for (int a = 0; a < 2; ++a) {
    o.X_OG_target[static_cast<std::size_t>(a)].p = o.contacts[static_cast<std::size_t>(a)].p_O;
    o.x_hint_O[static_cast<std::size_t>(a)] = Vector3d::UnitX();
  }
  return o;
}

TEST(VisualServo, DesiredPosesFaceTheirContactsAtTheStandoff) {
  std::mt19937_64 rng(3);
  const ServoObject o = box_like();
  for (int trial = 0; trial < 50; ++trial) {
    Transform X_BO{servo_random_rotation(rng), Vector3d(0.5, 0.1, 1.0)};
    const TaskTarget t = desired_tool_poses(X_BO, o, 0.025);
    for (std::size_t a = 0; a < 2; ++a) {
      const Vector3d n = X_BO.R * o.contacts[a].n_O;
      const Vector3d p_C = X_BO * o.contacts[a].p_O;
      // The pad's z axis points into its contact, the pad sits `standoff` out along the normal.
      EXPECT_NEAR(t.X_BT[a].R.col(2).dot(-n), 1.0, 1e-12);
      EXPECT_NEAR((t.X_BT[a].p - p_C).dot(n), 0.025, 1e-12);
      EXPECT_NEAR((t.X_BT[a].p - p_C - 0.025 * n).norm(), 0.0, 1e-12);
      // A proper rotation, the roll from the hint.
      EXPECT_NEAR((t.X_BT[a].R.transpose() * t.X_BT[a].R - Matrix3d::Identity()).norm(), 0.0, 1e-12);
      EXPECT_NEAR(t.X_BT[a].R.determinant(), 1.0, 1e-12);
      EXPECT_GT(t.X_BT[a].R.col(0).dot(X_BO.R * Vector3d::UnitX()), 0.99);
    }
  }
  // A hint along the normal still gives a valid pose.
  ServoObject bad = o;
  bad.x_hint_O[0] = Vector3d::UnitY();
  const TaskTarget t = desired_tool_poses(Transform{}, bad, 0.025);
  EXPECT_NEAR(t.X_BT[0].R.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(t.X_BT[0].R.col(2).dot(-Vector3d::UnitY()), 1.0, 1e-12);
}

TEST(VisualServo, ObjectPotentialPushesAwayOnlyInsideItsMargin) {
  VisualServoParams p;
  const Vector3d c(0.5, 0.2, 1.0);
  const Vector3d n = Vector3d(0.3, 1.0, 0.1).normalized();
  const double start = p.object_min_m + p.object_margin_m;
  for (double d : {-0.01, 0.0, 0.005, 0.012, start - 1e-4}) {
    const Vector3d v = object_wall_velocity(c + d * n + Vector3d(0.01, 0.0, -0.02).cross(n), c, n, p);
    EXPECT_GT(v.dot(n), 0.0) << d;
    EXPECT_NEAR(v.cross(n).norm(), 0.0, 1e-12);
    EXPECT_NEAR(v.norm(), p.gamma_object_1_s * (start - d), 1e-9);
  }
  for (double d : {start + 1e-6, p.standoff_m, 0.1})
    EXPECT_TRUE(object_wall_velocity(c + d * n, c, n, p).isZero(0.0)) << d;
  // At alignment the object potential is off (validate() demands it).
  EXPECT_FALSE(validate(p).has_value());
  VisualServoParams q = p;
  q.object_min_m = p.standoff_m;
  EXPECT_TRUE(validate(q).has_value());
}

TEST(VisualServo, BodyPotentialPushesRadiallyOutOnlyInsideItsMargin) {
  VisualServoParams p;
  const double start = p.body_radius_m + p.body_margin_m;
  for (double r : {0.1, 0.25, start - 1e-3}) {
    for (double phi : {0.0, 0.7, -2.0}) {
      const Vector3d pt(r * std::cos(phi), r * std::sin(phi), 1.3);
      const Vector3d v = body_wall_velocity(pt, p);
      const Vector3d radial(std::cos(phi), std::sin(phi), 0.0);
      EXPECT_NEAR(v.normalized().dot(radial), 1.0, 1e-12);
      EXPECT_NEAR(v.norm(), p.gamma_body_1_s * (start - r), 1e-9);
    }
  }
  EXPECT_TRUE(body_wall_velocity(Vector3d(start + 1e-6, 0.0, 0.4), p).isZero(0.0));
  EXPECT_TRUE(body_wall_velocity(Vector3d(0.3, 0.5, 0.4), p).isZero(0.0));
  EXPECT_TRUE(body_wall_velocity(Vector3d(0.0, 0.0, 1.0), p).allFinite());
}

TEST(VisualServo, ViewPotentialOffInsideTheConeAndTurnsTheCameraTowardTheTarget) {
  VisualServoParams p;
  CameraIntrinsics K;
  K.width_px = 640;
  K.height_px = 480;
  K.fx_px = K.fy_px = 550.0;
  K.cx_px = 319.5;
  K.cy_px = 239.5;
  const Eigen::Vector2d half = half_field_of_view(K);
  EXPECT_NEAR(half.x(), std::atan(320.0 / 550.0), 1e-12);
  EXPECT_NEAR(half.y(), std::atan(240.0 / 550.0), 1e-12);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int active = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Transform X_BC{servo_random_rotation(rng), Vector3d(u(rng), u(rng), 1.0 + u(rng))};
    // A target at angles (ax, ay) in C, 0.3 m away, some outside the cone, some behind.
    const double ax = 1.2 * u(rng), ay = 1.0 * u(rng);
    Vector3d dir_C(std::tan(ax), std::tan(ay), 1.0);
    if (trial % 10 == 0) dir_C.z() = -1.0;
    const Vector3d p_BG = X_BC * (0.3 * dir_C.normalized());
    const Vector3d w = fov_angular_velocity(X_BC, p_BG, half, p);
    const double lim_x = half.x() - p.fov_inset_rad - p.fov_band_rad;
    const double lim_y = half.y() - p.fov_inset_rad - p.fov_band_rad;
    const bool inside = dir_C.z() > 0 && std::abs(ax) <= lim_x && std::abs(ay) <= lim_y;
    if (inside) {
      EXPECT_TRUE(w.isZero(0.0)) << trial;
      continue;
    }
    ++active;
    ASSERT_GT(w.norm(), 0.0) << trial;
    // Turning the camera by a small step of w (about its own origin) brings the target nearer the
    // optical axis: the angle between z_C and the target direction decreases.
    const Vector3d d_B = (p_BG - X_BC.p).normalized();
    const double before = std::acos(std::clamp(X_BC.R.col(2).dot(d_B), -1.0, 1.0));
    const Matrix3d R1 = Eigen::AngleAxisd(1e-3 * w.norm(), w.normalized()).toRotationMatrix() * X_BC.R;
    const double after = std::acos(std::clamp(R1.col(2).dot(d_B), -1.0, 1.0));
    EXPECT_LT(after, before) << trial;
  }
  EXPECT_GT(active, 100);
}

TEST(VisualServo, ViewPotentialBringsAnEscapingTargetBackIntoView) {
  // Integrate the camera's rotation under the view term alone: a target outside the image
  // re-enters the potential's inner cone and the term then switches off.
  VisualServoParams p;
  const Eigen::Vector2d half(std::atan(320.0 / 550.0), std::atan(240.0 / 550.0));
  Transform X_BC;
  const Vector3d p_BG = Vector3d(0.25, -0.2, 0.3);  // ~40 deg right and ~34 deg up: out of the image
  for (int i = 0; i < 5000; ++i) {
    const Vector3d w = fov_angular_velocity(X_BC, p_BG, half, p);
    if (w.isZero(0.0)) break;
    X_BC.R = Eigen::AngleAxisd(0.002 * w.norm(), w.normalized()).toRotationMatrix() * X_BC.R;
  }
  const Vector3d q = X_BC.R.transpose() * (p_BG - X_BC.p);
  EXPECT_LE(std::abs(std::atan2(q.x(), q.z())), half.x() - p.fov_inset_rad - p.fov_band_rad + 1e-3);
  EXPECT_LE(std::abs(std::atan2(q.y(), q.z())), half.y() - p.fov_inset_rad - p.fov_band_rad + 1e-3);
}

// The servo of the next two tests: the box-like object turned 0.2 rad and moved off the home
// pads' midpoint; the servo iterated kinematically (q += dq) from home, both cameras as given.
struct ServoRun {
  ServoObject object;
  Transform X_BO;
  KinematicsData kin;
  ServoTerms terms;
};

ServoRun run_servo(const std::array<Eigen::Vector2d, 2>& half, int iterations) {
  const DualArmModel& model = servo_sda10();
  ServoRun r;
  forward_kinematics(model, model.q_home(), r.kin);
  r.object = box_like();
  for (std::size_t a = 0; a < 2; ++a) r.object.x_hint_O[a] = r.kin.X_BT[a].R.col(0);
  const Vector3d mid = 0.5 * (r.kin.X_BT[0].p + r.kin.X_BT[1].p);
  r.X_BO = Transform{Eigen::AngleAxisd(0.2, Vector3d::UnitZ()).toRotationMatrix(),
                     mid + Vector3d(0.04, 0.01, -0.03) - Vector3d(0.0, 0.0, 0.02)};
  TaskSpaceController ctl(model, TaskControlParams{});
  const VisualServoParams p;
  Vector15d q = model.q_home();
  Matrix12x15d Ja;
  Vector12d rhs;
  TaskControlOutput out;
  for (int i = 0; i < iterations; ++i) {
    forward_kinematics(model, q, r.kin);
    servo_rhs(r.kin, r.X_BO, r.object, p, half, ctl.gains(), ctl.error_limits(), Ja, rhs, r.terms);
    EXPECT_EQ(ctl.solve(r.kin, q, r.kin, Ja, rhs, out), Status::kOk);
    q += out.dq_rad;
  }
  forward_kinematics(model, q, r.kin);
  servo_rhs(r.kin, r.X_BO, r.object, p, half, ctl.gains(), ctl.error_limits(), Ja, rhs, r.terms);
  return r;
}

const Eigen::Vector2d kWideHalfFov(std::atan(320.0 / 550.0), std::atan(240.0 / 550.0));

TEST(VisualServo, ServoConvergesKinematicallyToTheDesiredPoses) {
  const ServoRun r = run_servo({kWideHalfFov, kWideHalfFov}, 5000);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_LT(r.terms.pos_err_m[a], 1e-4);
    EXPECT_LT(r.terms.rot_err_rad[a], 1e-3);
  }
  EXPECT_FALSE(r.terms.object_active);
  EXPECT_FALSE(r.terms.body_active);
  EXPECT_FALSE(r.terms.fov_active);
}

// Each wrist camera's field of view bounds its own arm's potential: a narrow right camera changes
// the right arm's correction only (the cycle once passed the left camera's to both).
TEST(VisualServo, EachArmsFieldOfViewPotentialUsesItsOwnCamera) {
  // At the pre-grasp alignment (where the servo converges with both targets in view).
  const ServoRun r = run_servo({kWideHalfFov, kWideHalfFov}, 5000);
  const Eigen::Vector2d narrow(0.02, 0.02);
  TaskSpaceController ctl(servo_sda10(), TaskControlParams{});
  const VisualServoParams p;
  Matrix12x15d Ja;
  Vector12d rhs;
  std::array<ServoTerms, 3> t;
  servo_rhs(r.kin, r.X_BO, r.object, p, {kWideHalfFov, kWideHalfFov}, ctl.gains(), ctl.error_limits(), Ja, rhs, t[0]);
  servo_rhs(r.kin, r.X_BO, r.object, p, {kWideHalfFov, narrow}, ctl.gains(), ctl.error_limits(), Ja, rhs, t[1]);
  servo_rhs(r.kin, r.X_BO, r.object, p, {narrow, kWideHalfFov}, ctl.gains(), ctl.error_limits(), Ja, rhs, t[2]);
  ASSERT_FALSE(t[0].fov_active);
  EXPECT_TRUE(t[1].fov_active);
  EXPECT_TRUE(t[2].fov_active);
  const int L = task_row(Arm::kLeft), R = task_row(Arm::kRight);
  // Narrow right: the right arm's rows change, the left's do not (and the other way round).
  EXPECT_EQ(t[1].correction.segment<6>(L), t[0].correction.segment<6>(L));
  EXPECT_GT((t[1].correction.segment<6>(R) - t[0].correction.segment<6>(R)).norm(), 1e-6);
  EXPECT_EQ(t[2].correction.segment<6>(R), t[0].correction.segment<6>(R));
  EXPECT_GT((t[2].correction.segment<6>(L) - t[0].correction.segment<6>(L)).norm(), 1e-6);
}

TEST(VisualServo, PoseFilterTakesTheFirstAndBlendsTheRest) {
  ObjectPoseFilter f(0.5);
  EXPECT_FALSE(f.valid());
  Transform a{Matrix3d::Identity(), Vector3d(1, 0, 0)};
  f.update(a);
  EXPECT_TRUE(f.valid());
  EXPECT_NEAR((f.estimate().p - a.p).norm(), 0.0, 1e-15);
  Transform b{Eigen::AngleAxisd(0.2, Vector3d::UnitZ()).toRotationMatrix(), Vector3d(0, 0, 0)};
  f.update(b);
  EXPECT_NEAR((f.estimate().p - Vector3d(0.5, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(rotation_angle_between(f.estimate().R, Matrix3d::Identity()), 0.1, 1e-9);
  Transform nan_pose{Matrix3d::Identity(), Vector3d(std::nan(""), 0, 0)};
  f.update(nan_pose);
  EXPECT_EQ(f.count(), 2U);
}

// Two planes: from exact plane centres and a rotation that is right only about the plane-to-plane
// axis (the roll), the true pose comes back exactly; the roll is kept; a depth error (along the axis)
// moves only the position, by half of it, and tilts nothing; degenerate input returns the input.
TEST(VisualServo, TwoPlanePoseRecoversTheRotationAcrossTheAxisFromTheCentres) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3d p_OP0(0.0, 0.167, 0.0), p_OP1(0.0, -0.167, 0.0);
  const Vector3d axis_O = (p_OP1 - p_OP0).normalized();
  for (int trial = 0; trial < 200; ++trial) {
    const Transform X_BO{servo_random_rotation(rng), Vector3d(0.5 + 0.1 * u(rng), 0.1 * u(rng), 1.0 + 0.1 * u(rng))};
    const Vector3d p_BP0 = X_BO * p_OP0, p_BP1 = X_BO * p_OP1;
    // Wrong by up to 0.05 rad about two axes across the squeeze axis, right about the axis itself.
    Vector3d w = 0.05 * Vector3d(u(rng), u(rng), u(rng));
    w -= axis_O * axis_O.dot(w);
    const Transform X_roll{X_BO.R * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix(),
                           X_BO.p + Vector3d(0.002, -0.001, 0.003)};
    const Transform X = two_plane_object_pose(X_roll, p_BP0, p_BP1, p_OP0, p_OP1);
    EXPECT_LT(rotation_angle_between(X.R, X_BO.R), 2e-7) << trial;  // acos' resolution near 0
    EXPECT_LT((X.p - X_BO.p).norm(), 1e-12) << trial;
    // A roll error about the axis is kept as it is.
    const Transform X_rolled{X_BO.R * Eigen::AngleAxisd(0.03, axis_O).toRotationMatrix(), X_BO.p};
    EXPECT_NEAR(rotation_angle_between(two_plane_object_pose(X_rolled, p_BP0, p_BP1, p_OP0, p_OP1).R, X_BO.R), 0.03,
                1e-9);
    // 2 mm of depth error on plane 1 (along the axis): the position moves by 1 mm, no tilt.
    const Vector3d axis_B = X_BO.R * axis_O;
    const Transform X_depth = two_plane_object_pose(X_BO, p_BP0, p_BP1 + 0.002 * axis_B, p_OP0, p_OP1);
    EXPECT_LT(rotation_angle_between(X_depth.R, X_BO.R), 2e-7);
    EXPECT_NEAR((X_depth.p - X_BO.p).norm(), 0.001, 1e-12);
  }
  const Transform X_in{Matrix3d::Identity(), Vector3d(1, 2, 3)};
  const Transform same = two_plane_object_pose(X_in, Vector3d::Zero(), Vector3d(0.0005, 0, 0), p_OP0, p_OP1);
  EXPECT_EQ(same.p, X_in.p);
  const Transform nan_in = two_plane_object_pose(X_in, Vector3d(std::nan(""), 0, 0), Vector3d::Zero(), p_OP0, p_OP1);
  EXPECT_EQ(nan_in.p, X_in.p);
}

}  // namespace
}  // namespace dualarm::control
