// Task-space controller invariants (STYLE.md sec. 13): each test states a property of the law in
// control/task_control.hpp and checks it on seeded random cases with explicit tolerances.
//  - the vector quaternion and its representation Jacobian against finite differences;
//  - one DLS step is a descent step of the K-weighted task error, and kinematic iteration converges;
//  - saturation: the commanded task velocity is the constant-velocity ramp K e_max, joint speeds
//    stay under the limit;
//  - joint position limits and virtual walls are never crossed by the commanded configuration;
//  - NaN in, zero out; validate() rejects every bad field; adaptive damping and the sigma_min estimate.
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>

#include <Eigen/SVD>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace dualarm::control {
namespace {

constexpr double kNaNTask = std::numeric_limits<double>::quiet_NaN();

const DualArmModel& sda10() {
  static const DualArmModel model(sda10_params());
  return model;
}

Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond quat(n(rng), n(rng), n(rng), n(rng));
  quat.normalize();
  return quat.toRotationMatrix();
}

Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

Matrix3d exp_so3(const Vector3d& w) {
  const double a = w.norm();
  if (a == 0.0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Vector3d sigma_of(const Matrix3d& R) {
  Vector3d eps;
  double eta = 0.0;
  vector_quaternion(R, eps, eta);
  return eps;
}

// Uniform in [lo + inset, hi - inset] per joint.
Vector15d random_q_inside(const DualArmModel& model, std::mt19937_64& rng, double inset) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vector15d q;
  for (int i = 0; i < kNumJoints; ++i) {
    const double lo = model.lower_rad()[i] + inset, hi = model.upper_rad()[i] - inset;
    q[i] = lo + (hi - lo) * u(rng);
  }
  return q;
}

TaskTarget target_at(const DualArmModel& model, const Vector15d& q) {
  KinematicsData kin;
  forward_kinematics(model, q, kin);
  TaskTarget t;
  t.X_BT = kin.X_BT;
  return t;
}

// The controller's error e (eq. 2 layout) and J_a = V J, computed here independently of step().
void task_error_and_Ja(const KinematicsData& kin, const TaskTarget& target, Vector12d& e, Matrix12x15d& Ja) {
  Ja = kin.J;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const int r = task_row(arm);
    Vector3d eps;
    double eta = 0.0;
    vector_quaternion(kin.X_BT[a].R * target.X_BT[a].R.transpose(), eps, eta);
    e.segment<3>(r) = eps;
    e.segment<3>(r + 3) = kin.X_BT[a].p - target.X_BT[a].p;
    Ja.block<3, kNumJoints>(r, 0) = vector_quaternion_jacobian(eps, eta) * kin.J.block<3, kNumJoints>(r, 0);
  }
}

Vector12d gains(const TaskControlParams& p) {
  Vector12d k;
  for (Arm arm : kArms) {
    k.segment<3>(task_row(arm)).setConstant(p.gain_rotation_1_s);
    k.segment<3>(task_row(arm) + 3).setConstant(p.gain_position_1_s);
  }
  return k;
}

Vector12d error_max(const TaskControlParams& p) {
  Vector12d m;
  for (Arm arm : kArms) {
    m.segment<3>(task_row(arm)).setConstant(p.error_max_rotation);
    m.segment<3>(task_row(arm) + 3).setConstant(p.error_max_position_m);
  }
  return m;
}

// sqrt(e^T K e): the controller's Lyapunov-like measure (J_a dq = -dt P K e_sat with P SPD).
double weighted_error(const KinematicsData& kin, const TaskTarget& target, const Vector12d& K) {
  Vector12d e;
  Matrix12x15d Ja;
  task_error_and_Ja(kin, target, e, Ja);
  return std::sqrt(e.dot(K.cwiseProduct(e)));
}

struct ArmErrors {
  double pos_m = 0.0;
  double rot_rad = 0.0;
};
ArmErrors max_pose_error(const KinematicsData& kin, const TaskTarget& target) {
  ArmErrors r;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    r.pos_m = std::max(r.pos_m, (kin.X_BT[a].p - target.X_BT[a].p).norm());
    r.rot_rad = std::max(r.rot_rad, rotation_angle_between(kin.X_BT[a].R, target.X_BT[a].R));
  }
  return r;
}

// The kinematic loop without dead time: q_measured = q_cmd = q, q += dq.
struct KinematicLoop {
  const DualArmModel& model;
  TaskSpaceController controller;
  Vector15d q;
  KinematicsData kin;
  TaskControlOutput out;

  KinematicLoop(const DualArmModel& m, const TaskControlParams& p, const Vector15d& q0)
      : model(m), controller(m, p), q(q0) {
    forward_kinematics(model, q, kin);
  }
  // One control step at q (kin must be FK at q); returns the status, leaves dq in out.
  Status step(const TaskTarget& target) { return controller.step(kin, q, kin, target, out); }
  void apply() {
    q += out.dq_rad;
    forward_kinematics(model, q, kin);
  }
};

// --- vector quaternion -------------------------------------------------------------------------

TEST(VectorQuaternion, EtaNonNegativeAndUnitNorm) {
  std::mt19937_64 rng(11);
  std::vector<Matrix3d> rotations;
  for (int i = 0; i < 2000; ++i) rotations.push_back(random_rotation(rng));
  // Half turns and near half turns, where the quaternion sign is ambiguous.
  for (int i = 0; i < 200; ++i) {
    const Vector3d axis = random_unit(rng);
    for (double angle :
         {std::numbers::pi, std::numbers::pi - 1e-9, std::numbers::pi - 1e-4, -std::numbers::pi + 1e-7, 3.0, -3.1})
      rotations.push_back(Eigen::AngleAxisd(angle, axis).toRotationMatrix());
  }
  for (const Vector3d& ax : {Vector3d(Vector3d::UnitX()), Vector3d(Vector3d::UnitY()), Vector3d(Vector3d::UnitZ())})
    rotations.push_back(Eigen::AngleAxisd(std::numbers::pi, ax).toRotationMatrix());
  rotations.push_back(Matrix3d::Identity());
  for (const Matrix3d& R : rotations) {
    Vector3d eps;
    double eta = -1.0;
    vector_quaternion(R, eps, eta);
    ASSERT_GE(eta, 0.0);
    ASSERT_NEAR(eps.squaredNorm() + eta * eta, 1.0, 1e-12);
    // The quaternion represents R: R = (eta^2 - |eps|^2) I + 2 eps eps^T + 2 eta [eps]x.
    const Matrix3d S = (Matrix3d() << 0, -eps.z(), eps.y(), eps.z(), 0, -eps.x(), -eps.y(), eps.x(), 0).finished();
    const Matrix3d R2 = (eta * eta - eps.squaredNorm()) * Matrix3d::Identity() + 2.0 * eps * eps.transpose() +
                        2.0 * eta * S;
    ASSERT_LT((R2 - R).norm(), 1e-12);
  }
}

TEST(VectorQuaternion, JacobianMatchesFiniteDifferenceForSpatialAngularVelocity) {
  std::mt19937_64 rng(12);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    // Random rotations, plus small and near-half-turn ones.
    Matrix3d R = random_rotation(rng);
    if (trial % 4 == 1) R = exp_so3(0.01 * n(rng) * random_unit(rng));
    if (trial % 4 == 2) R = Eigen::AngleAxisd(std::numbers::pi - 0.05, random_unit(rng)).toRotationMatrix();
    const Vector3d omega(n(rng), n(rng), n(rng));
    Vector3d eps;
    double eta = 0.0;
    vector_quaternion(R, eps, eta);
    if (eta < 1e-3) continue;  // sigma jumps (sign flip) at eta = 0; not differentiable there
    const Vector3d fd = (sigma_of(exp_so3(omega * dt) * R) - sigma_of(exp_so3(-omega * dt) * R)) / (2.0 * dt);
    const Vector3d an = vector_quaternion_jacobian(eps, eta) * omega;
    ASSERT_LT((fd - an).norm(), 1e-6) << "trial " << trial << " eta " << eta;
    ++checked;
  }
  EXPECT_GT(checked, 1900);
}

// --- descent and convergence ---------------------------------------------------------------------

// A random configuration away from joint limits (the potential inactive) and a target at a random
// nearby configuration (every joint perturbed by up to 0.2 rad). `well_conditioned` additionally
// asks that the smallest singular value of J be > 0.05 at both configurations.
struct ReachCase {
  Vector15d q0;
  TaskTarget target;
};
double smallest_singular_value_of_J(const Vector15d& q) {
  KinematicsData kin;
  forward_kinematics(sda10(), q, kin);
  return Eigen::JacobiSVD<Matrix12x15d>(kin.J).singularValues().minCoeff();
}
std::vector<ReachCase> reach_cases(int n, std::uint64_t seed, bool well_conditioned) {
  const DualArmModel& model = sda10();
  const double margin = TaskControlParams{}.joint_limit_margin_rad;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::vector<ReachCase> cases;
  while (static_cast<int>(cases.size()) < n) {
    ReachCase c;
    c.q0 = random_q_inside(model, rng, margin + 0.25);
    Vector15d qt = c.q0;
    for (int i = 0; i < kNumJoints; ++i) qt[i] += u(rng);
    if (well_conditioned && (smallest_singular_value_of_J(c.q0) <= 0.05 || smallest_singular_value_of_J(qt) <= 0.05))
      continue;
    c.target = target_at(model, qt);
    cases.push_back(c);
  }
  return cases;
}

TEST(TaskControl, OneStepStrictlyReducesTheWeightedErrorAt200RandomTargets) {
  // First order, J_a dq = -dt P K e_sat with P = A (A + beta I)^-1 symmetric positive definite, so
  // the K-weighted error sqrt(e^T K e) decreases whether or not damping or saturation is active.
  const DualArmModel& model = sda10();
  const TaskControlParams params;
  const Vector12d K = gains(params);
  int damped = 0, saturated = 0;
  const auto cases = reach_cases(200, 21, false);
  for (std::size_t k = 0; k < cases.size(); ++k) {
    KinematicLoop loop(model, params, cases[k].q0);
    const double before = weighted_error(loop.kin, cases[k].target, K);
    ASSERT_EQ(loop.step(cases[k].target), Status::kOk);
    ASSERT_FALSE(loop.out.position_limited);
    if (loop.out.damping > 0.0) ++damped;
    if ((loop.out.error.cwiseAbs() - error_max(params)).maxCoeff() > 0.0) ++saturated;
    loop.apply();
    const double after = weighted_error(loop.kin, cases[k].target, K);
    EXPECT_LT(after, before) << "case " << k << " damping " << loop.out.damping;
  }
  std::printf("[descent] 200 targets: %d with damping active, %d with saturated error\n", damped, saturated);
  EXPECT_GT(damped, 0);  // both regimes were exercised
  EXPECT_LT(damped, 200);
}

struct ConvergenceStats {
  int converged = 0;
  int total = 0;
  int error_increases = 0;  // steps at which the weighted error grew
  std::vector<std::size_t> failed;
};

ConvergenceStats iterate_to_targets(const std::vector<ReachCase>& cases, int max_steps) {
  const DualArmModel& model = sda10();
  const TaskControlParams params;
  const Vector12d K = gains(params);
  ConvergenceStats st;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    KinematicLoop loop(model, params, cases[k].q0);
    bool ok = false;
    double w_prev = weighted_error(loop.kin, cases[k].target, K);
    for (int s = 0; s < max_steps && !ok; ++s) {
      EXPECT_EQ(loop.step(cases[k].target), Status::kOk);
      loop.apply();
      EXPECT_TRUE(((loop.q - model.lower_rad()).minCoeff() >= 0.0 && (model.upper_rad() - loop.q).minCoeff() >= 0.0));
      const double w = weighted_error(loop.kin, cases[k].target, K);
      if (w > w_prev) ++st.error_increases;
      w_prev = w;
      const ArmErrors err = max_pose_error(loop.kin, cases[k].target);
      ok = err.pos_m < 1e-4 && err.rot_rad < 1e-3;
    }
    ++st.total;
    if (ok) ++st.converged;
    else st.failed.push_back(k);
  }
  return st;
}

// Under the sanitizers (10x slower) an eighth of the random targets: the same seeds, the same
// bounds; the full sets run in Release.
#if defined(DUALARM_SANITIZE)
constexpr int kConvergenceCaseDivisor = 8;
#else
constexpr int kConvergenceCaseDivisor = 1;
#endif

TEST(TaskControl, KinematicIterationConvergesForWellConditionedRandomTargets) {
  const int max_steps = 30000;  // 60 s of commanded motion
  const ConvergenceStats st = iterate_to_targets(reach_cases(200 / kConvergenceCaseDivisor, 22, true), max_steps);
  const double rate = static_cast<double>(st.converged) / static_cast<double>(st.total);
  std::printf("[convergence] well-conditioned: %d / %d reached (< 1e-4 m, < 1e-3 rad) within %d steps: %.1f%%\n",
              st.converged, st.total, max_steps, 100.0 * rate);
  for (std::size_t k : st.failed) std::printf("[convergence]   not reached: case %zu\n", k);
  EXPECT_GE(rate, 0.95);
  EXPECT_EQ(st.error_increases, 0);  // a descent method all the way
}

TEST(TaskControl, KinematicIterationNearSingularTargetsStillDescends) {
  // Without the conditioning filter about a third of the random targets lie near a singularity,
  // where the damping (beta_max = 0.02 >> sigma^2) slows convergence by sigma^2 / (sigma^2 + beta).
  // The rate is reported, not asserted; every step must still reduce the weighted error.
  const int max_steps = 30000;
  const ConvergenceStats st = iterate_to_targets(reach_cases(100 / kConvergenceCaseDivisor, 21, false), max_steps);
  std::printf("[convergence] unfiltered: %d / %d reached within %d steps: %.1f%%\n", st.converged, st.total, max_steps,
              100.0 * st.converged / st.total);
  EXPECT_EQ(st.error_increases, 0);
}

// --- saturation and velocity limits --------------------------------------------------------------

TaskTarget far_target(const KinematicsData& kin, double distance_m, double angle_rad) {
  TaskTarget t;
  const Vector3d dir = Vector3d(1.0, -1.0, 1.0).normalized();
  const Vector3d axis = Vector3d(1.0, 1.0, 1.0).normalized();
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    t.X_BT[a].p = kin.X_BT[a].p + distance_m * dir;
    t.X_BT[a].R = Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix() * kin.X_BT[a].R;
  }
  return t;
}

TEST(TaskControl, SaturationGivesTheConstantVelocityRampAndBoundsJointSpeeds) {
  const DualArmModel& model = sda10();
  const TaskControlParams default_params;
  const Vector12d emax = error_max(default_params);
  std::mt19937_64 rng(31);
  std::vector<Vector15d> configs{model.q_home()};
  for (int tries = 0; configs.size() < 40 && tries < 20000; ++tries) {
    const Vector15d q = random_q_inside(model, rng, default_params.joint_limit_margin_rad + 0.05);
    if (smallest_singular_value_of_J(q) > 0.15) configs.push_back(q);
  }
  ASSERT_EQ(configs.size(), 40u);
  int undamped = 0, velocity_limited = 0, cases = 0;
  // 3 rad: J_sigma nearly loses rank along the rotation axis (eta = cos 1.5), so damping is on;
  // 1.5 rad: still saturated in every component, and the pure pseudo-inverse where J_a allows.
  // Default gains (the clamp alone keeps joint speeds low) and 10x gains (the velocity limit binds).
  for (const double gain_factor : {1.0, 10.0}) {
    TaskControlParams params = default_params;
    params.gain_position_1_s *= gain_factor;
    params.gain_rotation_1_s *= gain_factor;
    const Vector12d K = gains(params);
    for (const double angle : {3.0, 1.5}) {
      for (std::size_t c = 0; c < configs.size(); ++c) {
        ++cases;
        KinematicLoop loop(model, params, configs[c]);
        const TaskTarget target = far_target(loop.kin, 2.0, angle);
        ASSERT_EQ(loop.step(target), Status::kOk);
        const TaskControlOutput out = loop.out;
        ASSERT_FALSE(out.position_limited);
        EXPECT_LE(out.velocity_scale, 1.0);
        EXPECT_GT(out.velocity_scale, 0.0);
        if (gain_factor > 1.0) {
          EXPECT_LT(out.velocity_scale, 1.0) << "config " << c;
        }
        if (out.velocity_scale < 1.0) ++velocity_limited;
        for (int i = 0; i < kNumJoints; ++i) {
          const double vmax = std::min(params.joint_velocity_limit_rad_s, model.velocity_max_rad_s()[i]);
          EXPECT_LE(std::abs(out.dq_rad[i]), vmax * params.period_s + 1e-15) << "joint " << i;
        }
        Vector12d e;
        Matrix12x15d Ja;
        task_error_and_Ja(loop.kin, target, e, Ja);
        ASSERT_GT((e.cwiseAbs() - emax).minCoeff(), 0.0);  // every component beyond its clamp
        const Vector12d ramp = -out.velocity_scale * K.cwiseProduct(e.cwiseMax(-emax).cwiseMin(emax));
        const Vector12d task_velocity = Ja * out.dq_rad / params.period_s;
        // Always: |J_a dq / dt| <= scale |K e_sat| (the DLS projector P has norm < 1).
        EXPECT_LE(task_velocity.norm(), ramp.norm() * (1.0 + 1e-9));
        if (out.damping == 0.0) {
          ++undamped;
          // The constant-velocity ramp per component: J_a dq / dt = -scale K clamp(e), up to the
          // 1e-9 regularization; so each tool's linear speed is at most K_p e_max sqrt(3).
          EXPECT_LT((task_velocity - ramp).norm(), 1e-6 * ramp.norm()) << "config " << c;
          for (Arm arm : kArms) {
            const double v = (loop.kin.J.block<3, kNumJoints>(task_row(arm) + 3, 0) * out.dq_rad).norm() /
                             params.period_s;
            EXPECT_LE(v, params.gain_position_1_s * params.error_max_position_m * std::sqrt(3.0) * (1.0 + 1e-6));
          }
        }
        // Clamped per component: twice as far away commands exactly the same increments.
        const TaskTarget farther = far_target(loop.kin, 4.0, angle);
        KinematicLoop loop2(model, params, configs[c]);
        ASSERT_EQ(loop2.step(farther), Status::kOk);
        EXPECT_EQ(loop2.out.dq_rad, out.dq_rad) << "config " << c;
      }
    }
  }
  std::printf("[saturation] %d huge-error cases: %d undamped (exact ramp checked), %d velocity-limited\n", cases,
              undamped, velocity_limited);
  EXPECT_GE(undamped, 40);
}

TEST(TaskControl, EffectiveVelocityLimitIsTheSmallerOfParameterAndRobot) {
  // 3 rad/s is above the torso's own 130 deg/s (2.27 rad/s) but below the fastest joint's limit, so
  // validate() accepts it; the torso must still be held to its own limit.
  const DualArmModel& model = sda10();
  TaskControlParams params;
  params.joint_velocity_limit_rad_s = 3.0;
  params.error_max_position_m = 10.0;  // make the torso want to move fast
  params.gain_position_1_s = 20.0;
  params.gain_rotation_1_s = 20.0;
  params.error_max_rotation = 1.0;
  ASSERT_FALSE(validate(params, model).has_value());
  KinematicLoop loop(model, params, model.q_home());
  // Both tools turned 1 rad about the torso axis: the torso is the natural joint to turn.
  TaskTarget target;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    target.X_BT[a].p = rotation_about(Vector3d::UnitZ(), 1.0) * loop.kin.X_BT[a].p;
    target.X_BT[a].R = rotation_about(Vector3d::UnitZ(), 1.0) * loop.kin.X_BT[a].R;
  }
  ASSERT_EQ(loop.step(target), Status::kOk);
  EXPECT_LT(loop.out.velocity_scale, 1.0);
  double worst_ratio = 0.0;
  int worst_joint = -1;
  for (int i = 0; i < kNumJoints; ++i) {
    const double vmax = std::min(3.0, model.velocity_max_rad_s()[i]);
    EXPECT_LE(std::abs(loop.out.dq_rad[i]), vmax * params.period_s + 1e-15) << "joint " << i;
    const double ratio = std::abs(loop.out.dq_rad[i]) / (vmax * params.period_s);
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst_joint = i;
    }
  }
  EXPECT_NEAR(worst_ratio, 1.0, 1e-12);  // uniform scaling puts exactly one joint at its limit
  std::printf("[velocity limit] binding joint %d\n", worst_joint);
}

// --- joint position limits -----------------------------------------------------------------------

// Drives joint j toward the given limit with a target that needs it 0.5 rad (torso: 200 deg) beyond;
// asserts every joint of q_cmd stays inside its limits on every step. Returns the closest approach
// to the driven limit and how many steps were position-limited.
struct LimitRun {
  double closest = 1e9;
  int limited = 0;
};
LimitRun drive_beyond_limit(const TaskControlParams& params, int j, double side, double start_inside, double target_q,
                            int steps) {
  const DualArmModel& model = sda10();
  const double limit = side > 0 ? model.upper_rad()[j] : model.lower_rad()[j];
  Vector15d q0 = model.q_home();
  q0[j] = limit - side * start_inside;
  Vector15d q_far = q0;
  q_far[j] = target_q;
  const TaskTarget target = target_at(model, q_far);
  KinematicLoop loop(model, params, q0);
  LimitRun r;
  for (int s = 0; s < steps; ++s) {
    EXPECT_EQ(loop.step(target), Status::kOk);
    if (loop.out.position_limited) ++r.limited;
    loop.apply();
    for (int i = 0; i < kNumJoints; ++i) {
      if (loop.q[i] < model.lower_rad()[i] || loop.q[i] > model.upper_rad()[i]) {
        ADD_FAILURE() << "driving joint " << j << " side " << side << ": joint " << i << " at " << loop.q[i]
                      << " outside [" << model.lower_rad()[i] << ", " << model.upper_rad()[i] << "] at step " << s;
        return r;
      }
    }
    r.closest = std::min(r.closest, side * (limit - loop.q[j]));
  }
  return r;
}

TEST(TaskControl, TorsoDrivenFarBeyondItsLimitNeverCrossesIt) {
  const DualArmModel& model = sda10();
  const double torso_200deg = 200.0 * std::numbers::pi / 180.0;  // limit 170 deg
  TaskControlParams with_potential;
  TaskControlParams hard_only;  // no joint-limit potential: only the clip on dq holds it
  hard_only.gamma_q_1_s = 0.0;
  const LimitRun soft = drive_beyond_limit(with_potential, 0, 1.0, 0.02, torso_200deg, 20000);
  const LimitRun hard = drive_beyond_limit(hard_only, 0, 1.0, 0.02, torso_200deg, 20000);
  std::printf(
      "[limits] torso toward +170 deg: with potential closest %.3g rad (%d steps clipped); "
      "hard clip only closest %.3g rad (%d steps clipped)\n",
      soft.closest, soft.limited, hard.closest, hard.limited);
  // Without the potential the torso is pressed onto the limit, exactly.
  EXPECT_GT(hard.limited, 0);
  EXPECT_EQ(hard.closest, 0.0);
  (void)model;
}

TEST(TaskControl, EveryJointDrivenBeyondEitherLimitNeverCrossesIt) {
  const DualArmModel& model = sda10();
  TaskControlParams with_potential;
  TaskControlParams hard_only;
  hard_only.gamma_q_1_s = 0.0;
  int pressed = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    for (double side : {-1.0, 1.0}) {
      const double limit = side > 0 ? model.upper_rad()[j] : model.lower_rad()[j];
      (void)drive_beyond_limit(with_potential, j, side, 0.01, limit + side * 0.5, 3000);
      const LimitRun hard = drive_beyond_limit(hard_only, j, side, 0.01, limit + side * 0.5, 3000);
      if (hard.limited > 0) ++pressed;
    }
  }
  std::printf("[limits] %d of %d joint/side cases pressed against the limit with the hard clip only\n", pressed,
              2 * kNumJoints);
  EXPECT_GT(pressed, kNumJoints);  // the cases do exercise the clip
}

TEST(TaskControl, CommandOutsideALimitOnlyMovesBackTowardIt) {
  const DualArmModel& model = sda10();
  std::mt19937_64 rng(41);
  KinematicsData kin_home;
  forward_kinematics(model, model.q_home(), kin_home);
  TaskControlParams hard_only;
  hard_only.gamma_q_1_s = 0.0;
  for (const TaskControlParams& params : {TaskControlParams{}, hard_only}) {
    TaskSpaceController controller(model, params);
    for (int j = 0; j < kNumJoints; ++j) {
      const double vdt = std::min(params.joint_velocity_limit_rad_s, model.velocity_max_rad_s()[j]) * params.period_s;
      for (double side : {-1.0, 1.0}) {
        for (double beyond : {1e-9, 0.5 * vdt, 0.05, 0.5}) {
          const double limit = side > 0 ? model.upper_rad()[j] : model.lower_rad()[j];
          Vector15d q_cmd = model.q_home();
          q_cmd[j] = limit + side * beyond;
          KinematicsData kin_cmd;
          forward_kinematics(model, q_cmd, kin_cmd);
          // Targets: hold at the (outside) command, push further out, and a random one.
          Vector15d q_out = q_cmd;
          q_out[j] += side * 0.3;
          for (const TaskTarget& target :
               {target_at(model, q_cmd), target_at(model, q_out), target_at(model, random_q_inside(model, rng, 0.3))}) {
            // Measured = commanded, and measured at home with the outside command still in flight.
            for (const KinematicsData* meas : {&kin_cmd, &kin_home}) {
              TaskControlOutput out;
              ASSERT_EQ(controller.step(*meas, q_cmd, kin_cmd, target, out), Status::kOk);
              // Strictly back toward the limit, at most one period at the velocity limit.
              EXPECT_GT(-side * out.dq_rad[j], 0.0) << "joint " << j << " side " << side << " beyond " << beyond;
              EXPECT_LE(std::abs(out.dq_rad[j]), vdt + 1e-15);
              const Vector15d next = q_cmd + out.dq_rad;
              for (int i = 0; i < kNumJoints; ++i) {
                if (i == j) {
                  // Never through the opposite limit; once back inside, stays inside.
                  EXPECT_GE(next[i], model.lower_rad()[i] - (side < 0 ? beyond : 0.0));
                  EXPECT_LE(next[i], model.upper_rad()[i] + (side > 0 ? beyond : 0.0));
                  continue;
                }
                EXPECT_GE(next[i], model.lower_rad()[i]);
                EXPECT_LE(next[i], model.upper_rad()[i]);
              }
            }
          }
        }
      }
    }
  }
}

// --- virtual walls -------------------------------------------------------------------------------

struct WallRun {
  double max_s = -1e9;   // largest (p - c).n of the commanded left tool over the run
  double final_s = 0.0;  // at the end
  int wall_limited = 0;
  Vector15d q;
};

WallRun run_against_wall(const TaskControlParams& params, const VirtualWall& wall, const Vector3d& offset, int steps) {
  const DualArmModel& model = sda10();
  KinematicLoop loop(model, params, model.q_home());
  TaskTarget target;
  target.X_BT = loop.kin.X_BT;
  target.X_BT[0].p += offset;
  WallRun r;
  for (int s = 0; s < steps; ++s) {
    EXPECT_EQ(loop.step(target), Status::kOk);
    if (loop.out.wall_limited) ++r.wall_limited;
    loop.apply();
    const double sd = (loop.kin.X_BT[0].p - wall.c_B).dot(wall.n_B);
    r.max_s = std::max(r.max_s, sd);
    r.final_s = sd;
  }
  r.q = loop.q;
  return r;
}

TEST(TaskControl, WallBetweenToolAndTargetIsNeverCrossed) {
  const DualArmModel& model = sda10();
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  VirtualWall wall;
  wall.c_B = kin.X_BT[0].p + Vector3d(0.0, 0.0, 0.05);
  wall.n_B = Vector3d::UnitZ();
  wall.margin_m = 0.03;
  wall.left = true;
  wall.right = false;
  TaskControlParams params;
  params.walls[0] = wall;
  params.num_walls = 1;
  // Straight up, and up-and-sideways (the tool must slide along the wall).
  for (const Vector3d& offset : {Vector3d(0.0, 0.0, 0.20), Vector3d(0.10, -0.05, 0.20)}) {
    const WallRun r = run_against_wall(params, wall, offset, 20000);
    std::printf("[wall] offset (%.2f %.2f %.2f): max (p-c).n = %.3g m, final %.3g m, wall-limited steps %d\n",
                offset.x(), offset.y(), offset.z(), r.max_s, r.final_s, r.wall_limited);
    EXPECT_LE(r.max_s, 1e-6);
    // Not stuck far away: it ends within the potential's margin of the wall.
    EXPECT_GE(r.final_s, -wall.margin_m);
  }
}

TEST(TaskControl, HardWallAloneIsNeverCrossed) {
  // Without the potential (gamma_p = 0) only the hard constraint on dq keeps the tool out; it is
  // pressed against the wall at the saturated speed for the whole run.
  const DualArmModel& model = sda10();
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  VirtualWall wall;
  wall.c_B = kin.X_BT[0].p + Vector3d(0.0, 0.0, 0.05);
  wall.n_B = Vector3d::UnitZ();
  wall.left = true;
  wall.right = false;
  TaskControlParams params;
  params.gamma_p_1_s = 0.0;
  params.walls[0] = wall;
  params.num_walls = 1;
  for (const Vector3d& offset : {Vector3d(0.0, 0.0, 0.20), Vector3d(0.10, -0.05, 0.20)}) {
    const WallRun r = run_against_wall(params, wall, offset, 20000);
    std::printf("[hard wall] offset (%.2f %.2f %.2f): max (p-c).n = %.3g m, final %.3g m, wall-limited steps %d\n",
                offset.x(), offset.y(), offset.z(), r.max_s, r.final_s, r.wall_limited);
    EXPECT_LE(r.max_s, 1e-6);
    EXPECT_GE(r.final_s, -1e-3);  // pressed against it
    EXPECT_GT(r.wall_limited, 0);
  }
}

TEST(TaskControl, WallHoldsWithHigherGainsWhileSliding) {
  // Valid parameters (K_p = 5 1/s, e_max = 0.2 m, default potential): the tool reaches the wall at
  // speed and slides along it toward a target above and to the side, with a joint at its velocity
  // limit. The commanded tool point must still never pass the wall.
  const DualArmModel& model = sda10();
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  VirtualWall wall;
  wall.c_B = kin.X_BT[0].p + Vector3d(0.0, 0.0, 0.05);
  wall.n_B = Vector3d::UnitZ();
  wall.left = true;
  wall.right = false;
  TaskControlParams params;
  params.gain_position_1_s = 5.0;
  params.error_max_position_m = 0.2;
  params.walls[0] = wall;
  params.num_walls = 1;
  ASSERT_FALSE(validate(params, model).has_value());
  const WallRun r = run_against_wall(params, wall, Vector3d(0.30, -0.05, 0.20), 20000);
  std::printf("[wall, K_p = 5] max (p-c).n = %.3g m, final %.3g m, wall-limited steps %d\n", r.max_s, r.final_s,
              r.wall_limited);
  EXPECT_LE(r.max_s, 1e-6);
}

TEST(TaskControl, WallForTheRightArmOnlyDoesNotAffectTheLeft) {
  const DualArmModel& model = sda10();
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  VirtualWall wall;
  wall.c_B = kin.X_BT[0].p + Vector3d(0.0, 0.0, 0.05);
  wall.n_B = Vector3d::UnitZ();
  wall.left = false;
  wall.right = true;
  TaskControlParams with_wall;
  with_wall.walls[0] = wall;
  with_wall.num_walls = 1;
  const TaskControlParams without_wall;
  KinematicLoop a(model, with_wall, model.q_home());
  KinematicLoop b(model, without_wall, model.q_home());
  TaskTarget target;
  target.X_BT = kin.X_BT;
  target.X_BT[0].p += Vector3d(0.0, 0.0, 0.20);
  for (int s = 0; s < 10000; ++s) {
    ASSERT_EQ(a.step(target), Status::kOk);
    ASSERT_EQ(b.step(target), Status::kOk);
    ASSERT_FALSE(a.out.wall_limited);
    ASSERT_EQ(a.out.dq_rad, b.out.dq_rad) << "step " << s;
    a.apply();
    b.apply();
  }
  // The left tool went through the (right-only) plane and reached its target.
  EXPECT_GT((a.kin.X_BT[0].p - wall.c_B).dot(wall.n_B), 0.1);
  EXPECT_LT((a.kin.X_BT[0].p - target.X_BT[0].p).norm(), 1e-4);
}

// --- non-finite inputs ---------------------------------------------------------------------------

TEST(TaskControl, NonFiniteInputsGiveZeroIncrements) {
  const DualArmModel& model = sda10();
  TaskSpaceController controller(model, TaskControlParams{});
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  const TaskTarget good = far_target(kin, 0.1, 0.2);
  auto expect_rejected = [&](const KinematicsData& k, const Vector15d& q_cmd, const TaskTarget& t, const char* what) {
    TaskControlOutput out;
    out.dq_rad.setConstant(0.123);
    EXPECT_EQ(controller.step(k, q_cmd, kin, t, out), Status::kNonFiniteInput) << what;
    EXPECT_TRUE(out.dq_rad.isZero(0.0)) << what;
    EXPECT_TRUE(out.dq_rad.allFinite()) << what;
  };
  TaskControlOutput ok;
  ASSERT_EQ(controller.step(kin, model.q_home(), kin, good, ok), Status::kOk);
  ASSERT_FALSE(ok.dq_rad.isZero(0.0));
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    for (int c = 0; c < 3; ++c) {
      TaskTarget t = good;
      t.X_BT[a].p[c] = kNaNTask;
      expect_rejected(kin, model.q_home(), t, "NaN target position");
      t = good;
      t.X_BT[a].p[c] = std::numeric_limits<double>::infinity();
      expect_rejected(kin, model.q_home(), t, "Inf target position");
      t = good;
      t.X_BT[a].R(c, (c + 1) % 3) = kNaNTask;
      expect_rejected(kin, model.q_home(), t, "NaN target rotation");
    }
  }
  for (int i = 0; i < kNumJoints; ++i) {
    Vector15d q = model.q_home();
    q[i] = kNaNTask;
    expect_rejected(kin, q, good, "NaN q_cmd");
    // A NaN measured configuration reaches step() as a NaN Jacobian.
    KinematicsData bad;
    forward_kinematics(model, q, bad);
    expect_rejected(bad, model.q_home(), good, "NaN measured configuration");
  }
}

// --- validate() ----------------------------------------------------------------------------------

struct BadParamCase {
  const char* name;
  void (*mutate)(TaskControlParams&);
  const char* field;
};

void PrintTo(const BadParamCase& c, std::ostream* os) { *os << c.name; }

class ValidateRejects : public ::testing::TestWithParam<BadParamCase> {};

TEST_P(ValidateRejects, TheBadField) {
  const DualArmModel& model = sda10();
  ASSERT_FALSE(validate(TaskControlParams{}, model).has_value());
  TaskControlParams p;
  GetParam().mutate(p);
  const auto err = validate(p, model);
  ASSERT_TRUE(err.has_value()) << GetParam().name;
  EXPECT_EQ(err->field, GetParam().field) << err->message;
  EXPECT_FALSE(err->message.empty());
  EXPECT_THROW(TaskSpaceController(model, p), std::invalid_argument);
}

VirtualWall good_wall() {
  VirtualWall w;
  w.c_B = Vector3d(0.5, 0.0, 1.0);
  w.n_B = Vector3d::UnitX();
  return w;
}

INSTANTIATE_TEST_SUITE_P(
    EachField, ValidateRejects,
    ::testing::Values(
        BadParamCase{"period_zero", [](TaskControlParams& p) { p.period_s = 0.0; }, "control.period_s"},
        BadParamCase{"period_nan", [](TaskControlParams& p) { p.period_s = kNaNTask; }, "control.period_s"},
        BadParamCase{"gain_rotation_zero", [](TaskControlParams& p) { p.gain_rotation_1_s = 0.0; },
                     "control.gain_rotation_1_s"},
        BadParamCase{"gain_rotation_inf",
                     [](TaskControlParams& p) { p.gain_rotation_1_s = std::numeric_limits<double>::infinity(); },
                     "control.gain_rotation_1_s"},
        BadParamCase{"gain_position_negative", [](TaskControlParams& p) { p.gain_position_1_s = -1.0; },
                     "control.gain_position_1_s"},
        BadParamCase{"error_max_rotation_zero", [](TaskControlParams& p) { p.error_max_rotation = 0.0; },
                     "control.error_max_rotation"},
        BadParamCase{"error_max_rotation_above_one", [](TaskControlParams& p) { p.error_max_rotation = 1.5; },
                     "control.error_max_rotation"},
        BadParamCase{"error_max_position_zero", [](TaskControlParams& p) { p.error_max_position_m = 0.0; },
                     "control.error_max_position_m"},
        BadParamCase{"damping_negative", [](TaskControlParams& p) { p.damping_max = -0.01; }, "control.damping_max"},
        BadParamCase{"damping_nan", [](TaskControlParams& p) { p.damping_max = kNaNTask; }, "control.damping_max"},
        BadParamCase{"singular_threshold_zero", [](TaskControlParams& p) { p.singular_threshold = 0.0; },
                     "control.singular_threshold"},
        BadParamCase{"velocity_limit_zero", [](TaskControlParams& p) { p.joint_velocity_limit_rad_s = 0.0; },
                     "control.joint_velocity_limit_rad_s"},
        BadParamCase{"velocity_limit_above_robot",
                     [](TaskControlParams& p) { p.joint_velocity_limit_rad_s = 10.0; },  // robot max 400 deg/s
                     "control.joint_velocity_limit_rad_s"},
        BadParamCase{"joint_limit_margin_negative", [](TaskControlParams& p) { p.joint_limit_margin_rad = -0.1; },
                     "control.joint_limit_margin_rad"},
        BadParamCase{"gamma_q_negative", [](TaskControlParams& p) { p.gamma_q_1_s = -1.0; }, "control.gamma_q_1_s"},
        BadParamCase{"gamma_p_nan", [](TaskControlParams& p) { p.gamma_p_1_s = kNaNTask; }, "control.gamma_p_1_s"},
        BadParamCase{"num_walls_negative", [](TaskControlParams& p) { p.num_walls = -1; }, "control.walls"},
        BadParamCase{"num_walls_too_many", [](TaskControlParams& p) { p.num_walls = kMaxWalls + 1; }, "control.walls"},
        BadParamCase{"wall_point_nan",
                     [](TaskControlParams& p) {
                       p.num_walls = 2;
                       p.walls[0] = good_wall();
                       p.walls[1] = good_wall();
                       p.walls[1].c_B.y() = kNaNTask;
                     },
                     "control.walls[1].point"},
        BadParamCase{"wall_normal_not_unit",
                     [](TaskControlParams& p) {
                       p.num_walls = 1;
                       p.walls[0] = good_wall();
                       p.walls[0].n_B = Vector3d(0.0, 0.0, 2.0);
                     },
                     "control.walls[0].normal"},
        BadParamCase{"wall_normal_nan",
                     [](TaskControlParams& p) {
                       p.num_walls = 1;
                       p.walls[0] = good_wall();
                       p.walls[0].n_B = Vector3d(kNaNTask, 0.0, 1.0);
                     },
                     "control.walls[0].normal"},
        BadParamCase{"wall_margin_negative",
                     [](TaskControlParams& p) {
                       p.num_walls = 1;
                       p.walls[0] = good_wall();
                       p.walls[0].margin_m = -0.01;
                     },
                     "control.walls[0].margin_m"}),
    [](const ::testing::TestParamInfo<BadParamCase>& case_info) { return std::string(case_info.param.name); });

// --- adaptive damping ----------------------------------------------------------------------------

TEST(TaskControl, DampingAtTheStretchedSingularPoseKeepsTheStepBounded) {
  const DualArmModel& model = sda10();
  const TaskControlParams params;
  const Vector15d q0 = Vector15d::Zero();  // both arms straight out: many zero singular values
  KinematicsData kin;
  forward_kinematics(model, q0, kin);
  const TaskTarget target = far_target(kin, 0.05, 0.1);
  Vector12d e;
  Matrix12x15d Ja;
  task_error_and_Ja(kin, target, e, Ja);
  const double s_true = Eigen::JacobiSVD<Matrix12x15d>(Ja).singularValues().minCoeff();
  ASSERT_LT(s_true, 1e-6);
  TaskSpaceController controller(model, params);
  for (int s = 0; s < 5; ++s) {
    TaskControlOutput out;
    ASSERT_EQ(controller.step(kin, q0, kin, target, out), Status::kOk);
    EXPECT_LT(out.sigma_min, 1e-3);
    EXPECT_GT(out.damping, 0.0);
    EXPECT_LE(out.damping, params.damping_max);
    EXPECT_NEAR(out.damping, params.damping_max * (1.0 - std::pow(out.sigma_min / params.singular_threshold, 2)),
                1e-15);
    ASSERT_TRUE(out.dq_rad.allFinite());
    ASSERT_TRUE(out.qdot_rad_s.allFinite());
    for (int i = 0; i < kNumJoints; ++i)
      EXPECT_LE(std::abs(out.dq_rad[i]), params.joint_velocity_limit_rad_s * params.period_s + 1e-15);
    // The DLS bound: |J^T (J J^T + beta I)^-1 r| <= |r| / (2 sqrt(beta)) for any J.
    const Vector12d emax = error_max(params);
    const Vector12d rhs = gains(params).cwiseProduct(e.cwiseMax(-emax).cwiseMin(emax));
    EXPECT_LE(out.qdot_rad_s.norm(), rhs.norm() / (2.0 * std::sqrt(out.damping)) * (1.0 + 1e-9));
  }
}

TEST(TaskControl, NoDampingAtTheWellConditionedHomePose) {
  const DualArmModel& model = sda10();
  const TaskControlParams params;
  KinematicsData kin;
  forward_kinematics(model, model.q_home(), kin);
  TaskSpaceController controller(model, params);
  // (Not for rotation errors near pi: there J_sigma's eigenvalue eta / 2 along the rotation axis
  // vanishes and J_a is singular by representation, so damping rightly engages.)
  for (const TaskTarget& target :
       {target_at(model, model.q_home()), far_target(kin, 0.05, 0.1), far_target(kin, 2.0, 1.5)}) {
    for (int s = 0; s < 5; ++s) {
      TaskControlOutput out;
      ASSERT_EQ(controller.step(kin, model.q_home(), kin, target, out), Status::kOk);
      EXPECT_EQ(out.damping, 0.0);
      EXPECT_GT(out.sigma_min, params.singular_threshold);
    }
  }
}

TEST(TaskControl, SigmaMinEstimateAgreesWithSvdAfterWarmSteps) {
  const DualArmModel& model = sda10();
  const TaskControlParams params;
  std::mt19937_64 rng(51);
  std::vector<Vector15d> configs{model.q_home()};
  for (int i = 0; i < 30; ++i) configs.push_back(random_q_inside(model, rng, 0.2));
  double worst = 0.0;
  for (std::size_t c = 0; c < configs.size(); ++c) {
    KinematicsData kin;
    forward_kinematics(model, configs[c], kin);
    const TaskTarget target = far_target(kin, 0.05, 0.3);  // J_sigma away from 1/2 I
    Vector12d e;
    Matrix12x15d Ja;
    task_error_and_Ja(kin, target, e, Ja);
    const auto sv = Eigen::JacobiSVD<Matrix12x15d>(Ja).singularValues();
    const double s_min = sv.minCoeff();
    TaskSpaceController controller(model, params);
    TaskControlOutput out;
    for (int s = 0; s < 10; ++s) ASSERT_EQ(controller.step(kin, configs[c], kin, target, out), Status::kOk);
    const double rel = std::abs(out.sigma_min - s_min) / s_min;
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-3) << "config " << c << ": estimate " << out.sigma_min << " svd " << s_min << " next "
                         << sv[sv.size() - 2];
    // The damping follows the estimate by the documented law.
    const double s0 = params.singular_threshold;
    const double beta = out.sigma_min < s0 ? params.damping_max * (1.0 - std::pow(out.sigma_min / s0, 2)) : 0.0;
    EXPECT_NEAR(out.damping, beta, 1e-15);
  }
  std::printf("[sigma_min] worst relative error over %zu configurations after 10 steps: %.2e\n", configs.size(), worst);
}

// Holding an object (closed_chain), the joint-limit repulsion of the default mode lives in the
// task's null space: with no task (rhs = 0) and a joint inside its margin, the step moves the joints
// so that rho_q decreases, but the tools (J_a qdot) do not move. Eq. 11's coupled mode instead moves
// the tools, as one rigid body. Every joint, both sides, at a well-conditioned pose.
TEST(TaskControl, ClosedChainJointLimitRepulsionStaysInTheTaskNullSpace) {
  const DualArmModel& model = sda10();
  TaskControlParams coupled;
  coupled.closed_chain_limits = ClosedChainLimits::kCoupled;
  TaskSpaceController null_space(model, TaskControlParams{});
  TaskSpaceController eq11(model, coupled);
  ASSERT_EQ(TaskControlParams{}.closed_chain_limits, ClosedChainLimits::kNullSpace);
  int moved_joints = 0;
  for (int j = 1; j < kNumJoints; ++j) {  // the arm joints (the torso moves both tools anyway)
    for (double side : {-1.0, 1.0}) {
      Vector15d q = model.q_home();
      q[j] = (side > 0 ? model.upper_rad()[j] : model.lower_rad()[j]) - side * 0.05;  // 2.9 deg inside
      KinematicsData kin;
      forward_kinematics(model, q, kin);
      Vector15d grad;
      ASSERT_GT(joint_limit_potential(model, TaskControlParams{}.joint_limit_margin_rad, q, grad), 0.0);
      TaskControlOutput out;
      ASSERT_EQ(null_space.solve(kin, q, kin, kin.J, Vector12d::Zero(), out, true), Status::kOk);
      const Vector15d& qdot = out.qdot_rad_s;
      if (out.sigma_min < 0.1) continue;  // the projector is exact only without damping
      EXPECT_LE((kin.J * qdot).norm(), 1e-6 * (1.0 + qdot.norm())) << "joint " << j << " side " << side;
      EXPECT_LE(grad.dot(qdot), 0.0) << "joint " << j;  // rho_q does not increase
      if (qdot.norm() > 1e-3) ++moved_joints;
      TaskControlOutput out11;
      ASSERT_EQ(eq11.solve(kin, q, kin, kin.J, Vector12d::Zero(), out11, true), Status::kOk);
      EXPECT_GT((kin.J * out11.qdot_rad_s).norm(), 1e-3) << "joint " << j;  // eq. 11 moves the tools
    }
  }
  EXPECT_GT(moved_joints, 10);  // the redundancy really is used
  TaskControlParams bad;
  bad.closed_chain_limits = static_cast<ClosedChainLimits>(7);
  const auto err = validate(bad, model);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->field, "control.closed_chain_limits");
}

}  // namespace
}  // namespace dualarm::control
