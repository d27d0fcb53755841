// Squeeze-force control invariants (control/force_control.hpp), the Appendix B stability analysis
// checked two independent ways, and the Fig. 8 zeta_f trend on a delayed 1-D squeeze loop.
//  - g(.), zeta(.) (eq. 7) and alpha(.) (eq. 17): continuity, oddness, branch values, ranges;
//  - set-points (eq. 16): f_R^d - f_L^d = eta_g, the pad underneath carries the load;
//  - pad velocities (eq. 6): direction, zeta_f factor, dead zone, open loop, speed clamp;
//  - LoadEstimator: the constant latch is the sample mean, the online filter has the configured tau;
//  - Appendix B: the roots of eq. 29 against the eigenvalues of the 1-D model's state matrix, and the
//    simulated decay rates against the roots;
//  - Fig. 8: larger zeta_f -> larger undershoot, smaller zeta_f -> larger error at a fixed time.
// Run `dualarm_control_tests --gtest_filter='Appendix*'` to print the numbers quoted in
// docs/force-control.md.
#include <dualarm/control/force_control.hpp>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace dualarm::control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// ---------------------------------------------------------------------------------------------
// Scalar functions

TEST(ForceControl, DeadZoneIsContinuousOddAndUnitSlopeOutside) {
  for (double w : {0.0, 0.3, 2.0}) {
    for (double x = -5.0; x <= 5.0; x += 0.01) {
      EXPECT_DOUBLE_EQ(dead_zone(-x, w), -dead_zone(x, w));
      if (std::abs(x) <= w) {
        EXPECT_EQ(dead_zone(x, w), 0.0);
      } else {
        EXPECT_NEAR(dead_zone(x, w), x - std::copysign(w, x), 1e-12);
      }
    }
    // Continuity at the edges of the zone.
    for (double s : {-1.0, 1.0}) {
      EXPECT_NEAR(dead_zone(s * (w + 1e-9), w), 0.0, 2e-9);
      EXPECT_EQ(dead_zone(s * w, w), 0.0);
    }
  }
  EXPECT_EQ(dead_zone(1.0, -1.0), 1.0);  // negative width acts as no dead zone
}

TEST(ForceControl, GainScheduleIsContinuousWithOuterBranchesOneAndZetaF) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double eta_d = 1.0 + 40.0 * u(rng);
    const double eta1 = eta_d + 0.5 + 20.0 * u(rng);
    const double zf = 0.99 * u(rng);
    const double h = 1e-9;
    // Below eta_d: 1; at and above eta1: zeta_f.
    EXPECT_EQ(squeeze_gain_schedule(eta_d - 1.0, eta_d, eta1, zf), 1.0);
    EXPECT_EQ(squeeze_gain_schedule(eta_d - h, eta_d, eta1, zf), 1.0);
    EXPECT_EQ(squeeze_gain_schedule(eta1, eta_d, eta1, zf), zf);
    EXPECT_EQ(squeeze_gain_schedule(eta1 + 5.0, eta_d, eta1, zf), zf);
    // Continuity at both break points.
    EXPECT_NEAR(squeeze_gain_schedule(eta_d, eta_d, eta1, zf), 1.0, 1e-12);
    EXPECT_NEAR(squeeze_gain_schedule(eta1 - h, eta_d, eta1, zf), zf, 1e-8);
    // Monotone non-increasing and inside [zeta_f, 1] everywhere.
    double prev = 2.0;
    for (double eta = eta_d - 5.0; eta < eta1 + 5.0; eta += 0.05) {
      const double z = squeeze_gain_schedule(eta, eta_d, eta1, zf);
      EXPECT_LE(z, prev + 1e-12);
      EXPECT_GE(z, zf - 1e-12);
      EXPECT_LE(z, 1.0 + 1e-12);
      prev = z;
    }
    // Linear in the middle: the midpoint is the mean of the ends.
    EXPECT_NEAR(squeeze_gain_schedule(0.5 * (eta_d + eta1), eta_d, eta1, zf), 0.5 * (1.0 + zf), 1e-12);
  }
}

TEST(ForceControl, LoadPartitionRangeContinuityAndOuterValues) {
  for (double delta : {0.05, 0.3, 1.0}) {
    EXPECT_EQ(load_partition(delta + 1e-6, delta), 0.0);
    EXPECT_EQ(load_partition(1.0 + delta, delta), 0.0);
    EXPECT_EQ(load_partition(-delta - 1e-6, delta), 1.0);
    EXPECT_EQ(load_partition(-1.0 - delta, delta), 1.0);
    EXPECT_NEAR(load_partition(0.0, delta), 0.5, 1e-15);
    EXPECT_NEAR(load_partition(delta, delta), 0.0, 1e-15);
    EXPECT_NEAR(load_partition(-delta, delta), 1.0, 1e-15);
    double prev = load_partition(-1.0, delta);
    for (double x = -1.0; x <= 1.0; x += 1e-4) {
      const double a = load_partition(x, delta);
      EXPECT_GE(a, 0.0);
      EXPECT_LE(a, 1.0);
      EXPECT_LE(std::abs(a - prev), 1e-4 / (2.0 * delta) + 1e-12);  // Lipschitz 1/(2 delta): continuous
      EXPECT_NEAR(a + load_partition(-x, delta), 1.0, 1e-12);       // symmetric partition
      prev = a;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Set-points

TEST(Squeeze, SetpointsBalanceTheLoadForRandomGeometry) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 50.0);
  const SqueezeParams p;
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3d h = random_unit(rng);
    const Vector3d hg = random_unit(rng);
    const double W = u(rng);
    const SqueezeSetpoints s = squeeze_setpoints(p, h, hg, W);
    EXPECT_NEAR(s.eta_g_n, W * h.dot(hg), 1e-12);
    EXPECT_NEAR(s.f_R_n - s.f_L_n, s.eta_g_n, 1e-12);
    EXPECT_GE(s.alpha, 0.0);
    EXPECT_LE(s.alpha, 1.0);
    // Pads pushing with exactly the set-points hold the object still along the axis (eq. 15):
    // F_L = f_L^d h, F_R = -f_R^d h, F_g = W h_g.
    const Vector3d F_L = s.f_L_n * h, F_R = -s.f_R_n * h, F_g = W * hg;
    EXPECT_NEAR(h.dot(F_L + F_R + F_g), 0.0, 1e-10);
    // Neither pad goes below eta_s by more than the partition's worst case W delta / 8.
    EXPECT_GE(std::min(s.f_L_n, s.f_R_n), p.setpoint_n - W * p.partition_delta / 8.0 - 1e-12);
  }
}

TEST(Squeeze, LowerPadCarriesTheLoadWhenVertical) {
  const SqueezeParams p;
  const Vector3d down(0.0, 0.0, -1.0);
  const double W = 30.0;
  // Right pad below the left one: h_LR points down.
  SqueezeSetpoints s = squeeze_setpoints(p, down, down, W);
  EXPECT_EQ(s.alpha, 0.0);
  EXPECT_DOUBLE_EQ(s.f_L_n, p.setpoint_n);
  EXPECT_DOUBLE_EQ(s.f_R_n, p.setpoint_n + W);
  // Left pad below: h_LR points up.
  s = squeeze_setpoints(p, -down, down, W);
  EXPECT_EQ(s.alpha, 1.0);
  EXPECT_DOUBLE_EQ(s.f_L_n, p.setpoint_n + W);
  EXPECT_DOUBLE_EQ(s.f_R_n, p.setpoint_n);
  // Tilted 60 deg from horizontal (x = sin 60 > delta): still all on the lower pad.
  const Vector3d tilted = Vector3d(0.5, 0.0, -std::sqrt(3.0) / 2.0);
  s = squeeze_setpoints(p, tilted, down, W);
  EXPECT_GT(s.f_R_n, s.f_L_n);
  EXPECT_DOUBLE_EQ(s.f_L_n, p.setpoint_n);
  // Horizontal: both eta_s.
  s = squeeze_setpoints(p, Vector3d::UnitX(), down, W);
  EXPECT_DOUBLE_EQ(s.f_L_n, p.setpoint_n);
  EXPECT_DOUBLE_EQ(s.f_R_n, p.setpoint_n);
  EXPECT_DOUBLE_EQ(s.alpha, 0.5);
  // Slightly tilted inside the band: the lower pad still carries more.
  for (double x : {-0.2, -0.05, 0.05, 0.2}) {
    const Vector3d h = Vector3d(std::sqrt(1.0 - x * x), 0.0, -x);  // h . down = x
    s = squeeze_setpoints(p, h, down, W);
    if (x > 0.0) {
      EXPECT_GT(s.f_R_n, s.f_L_n);
    } else {
      EXPECT_GT(s.f_L_n, s.f_R_n);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Pad velocities (eq. 6)

struct PadCase {
  SqueezeParams p;
  SqueezeSetpoints s;
  Vector3d h;
};

PadCase pad_case() {
  PadCase c;
  c.h = Vector3d(1.0, 2.0, -0.5).normalized();
  c.s = squeeze_setpoints(c.p, c.h, Vector3d(0.0, 0.0, -1.0), 12.0);
  return c;
}

TEST(Squeeze, UnderSqueezedPadsMoveInOverSqueezedBackOff) {
  const PadCase c = pad_case();
  const double K = c.p.gain_m_s_n, dz = c.p.dead_zone_n;
  for (double e : {-15.0, -4.0, -1.0}) {  // under-squeezed: zeta = 1
    const SqueezeOutput o = squeeze_velocities(c.p, c.s, (c.s.f_L_n + e) * c.h, -(c.s.f_R_n + e) * c.h, c.h);
    ASSERT_EQ(o.status, Status::kOk);
    EXPECT_NEAR(o.e_L_n, e, 1e-12);
    EXPECT_NEAR(o.e_R_n, e, 1e-12);
    EXPECT_EQ(o.zeta_L, 1.0);
    EXPECT_GT(o.v_L_B.dot(c.h), 0.0);  // left moves toward the right pad (the object)
    EXPECT_LT(o.v_R_B.dot(c.h), 0.0);  // right moves toward the left
    EXPECT_NEAR(o.v_L_B.dot(c.h), K * (-e - dz), 1e-15);
    EXPECT_NEAR((o.v_L_B - c.h * o.v_L_B.dot(c.h)).norm(), 0.0, 1e-15);  // along the axis only
  }
  for (double e : {1.0, 5.0, 10.0, 25.0}) {  // over-squeezed: back off, by zeta of eq. 7
    const SqueezeOutput o = squeeze_velocities(c.p, c.s, (c.s.f_L_n + e) * c.h, -(c.s.f_R_n + e) * c.h, c.h);
    EXPECT_LT(o.v_L_B.dot(c.h), 0.0);
    EXPECT_GT(o.v_R_B.dot(c.h), 0.0);
    const double zeta = squeeze_gain_schedule(c.s.f_L_n + e, c.s.f_L_n, c.s.f_L_n + c.p.upper_offset_n, c.p.zeta_f);
    EXPECT_NEAR(o.v_L_B.norm(), zeta * K * (e - dz), 1e-15);
    if (e >= c.p.upper_offset_n) {
      EXPECT_EQ(o.zeta_L, c.p.zeta_f);
    }
  }
  // Symmetric errors: backing off above eta1 is zeta_f times as fast as pushing in.
  const double e = 20.0;
  const SqueezeOutput in = squeeze_velocities(c.p, c.s, (c.s.f_L_n - e) * c.h, -(c.s.f_R_n - e) * c.h, c.h);
  const SqueezeOutput out = squeeze_velocities(c.p, c.s, (c.s.f_L_n + e) * c.h, -(c.s.f_R_n + e) * c.h, c.h);
  EXPECT_NEAR(out.v_L_B.norm() / in.v_L_B.norm(), c.p.zeta_f, 1e-12);
  EXPECT_NEAR(out.v_R_B.norm() / in.v_R_B.norm(), c.p.zeta_f, 1e-12);
}

TEST(Squeeze, ForcesAcrossTheAxisDoNotMoveThePads) {
  const PadCase c = pad_case();
  const Vector3d t = c.h.unitOrthogonal();
  const SqueezeOutput o = squeeze_velocities(c.p, c.s, c.s.f_L_n * c.h + 7.0 * t, -c.s.f_R_n * c.h - 3.0 * t, c.h);
  EXPECT_EQ(o.v_L_B.norm(), 0.0);
  EXPECT_EQ(o.v_R_B.norm(), 0.0);
}

TEST(Squeeze, DeadZoneOpenLoopAndSpeedClamp) {
  PadCase c = pad_case();
  // Inside the dead zone: no motion.
  for (double e : {-0.29, 0.0, 0.29}) {
    const SqueezeOutput o = squeeze_velocities(c.p, c.s, (c.s.f_L_n + e) * c.h, -(c.s.f_R_n + e) * c.h, c.h);
    EXPECT_EQ(o.v_L_B.norm(), 0.0);
    EXPECT_EQ(o.v_R_B.norm(), 0.0);
  }
  // Open loop: zero, but the forces are still reported.
  c.p.open_loop = true;
  SqueezeOutput o = squeeze_velocities(c.p, c.s, (c.s.f_L_n - 10.0) * c.h, -(c.s.f_R_n - 10.0) * c.h, c.h);
  EXPECT_EQ(o.v_L_B.norm(), 0.0);
  EXPECT_EQ(o.v_R_B.norm(), 0.0);
  EXPECT_NEAR(o.e_L_n, -10.0, 1e-12);
  // Clamp: a huge error saturates at max_speed, in the right direction.
  c.p.open_loop = false;
  o = squeeze_velocities(c.p, c.s, (c.s.f_L_n - 1e4) * c.h, -(c.s.f_R_n - 1e4) * c.h, c.h);
  EXPECT_NEAR(o.v_L_B.norm(), c.p.max_speed_m_s, 1e-15);
  EXPECT_NEAR(o.v_R_B.norm(), c.p.max_speed_m_s, 1e-15);
  EXPECT_GT(o.v_L_B.dot(c.h), 0.0);
  // The task-velocity stacking.
  const Vector12d v = squeeze_task_velocity(o);
  EXPECT_EQ(v.segment<3>(0).norm(), 0.0);
  EXPECT_EQ(v.segment<3>(6).norm(), 0.0);
  EXPECT_EQ((v.segment<3>(3) - o.v_L_B).norm(), 0.0);
  EXPECT_EQ((v.segment<3>(9) - o.v_R_B).norm(), 0.0);
  // Non-finite input: zero out, flagged.
  o = squeeze_velocities(c.p, c.s, Vector3d(kNaN, 0.0, 0.0), Vector3d::Zero(), c.h);
  EXPECT_EQ(o.status, Status::kNonFiniteInput);
  EXPECT_EQ(o.v_L_B.norm(), 0.0);
}

TEST(Squeeze, ValidateRejectsEveryBadField) {
  EXPECT_FALSE(validate(SqueezeParams{}).has_value());
  struct Bad {
    void (*mutate)(SqueezeParams&);
    const char* field;
  };
  const Bad bad[] = {
      {[](SqueezeParams& p) { p.setpoint_n = 0.0; }, "squeeze.setpoint_n"},
      {[](SqueezeParams& p) { p.setpoint_n = kNaN; }, "squeeze.setpoint_n"},
      {[](SqueezeParams& p) { p.upper_offset_n = 0.0; }, "squeeze.upper_offset_n"},
      {[](SqueezeParams& p) { p.zeta_f = 1.0; }, "squeeze.zeta_f"},
      {[](SqueezeParams& p) { p.zeta_f = -0.1; }, "squeeze.zeta_f"},
      {[](SqueezeParams& p) { p.gain_m_s_n = -1e-4; }, "squeeze.gain_m_s_n"},
      {[](SqueezeParams& p) { p.dead_zone_n = -0.1; }, "squeeze.dead_zone_n"},
      {[](SqueezeParams& p) { p.max_speed_m_s = 0.0; }, "squeeze.max_speed_m_s"},
      {[](SqueezeParams& p) { p.partition_delta = 0.0; }, "squeeze.partition_delta"},
      {[](SqueezeParams& p) { p.partition_delta = 1.5; }, "squeeze.partition_delta"},
  };
  for (const Bad& b : bad) {
    SqueezeParams p;
    b.mutate(p);
    const auto e = validate(p);
    ASSERT_TRUE(e.has_value()) << b.field;
    EXPECT_EQ(e->field, b.field);
  }
  LoadEstimatorParams lp;
  EXPECT_FALSE(validate(lp).has_value());
  lp.window_samples = 0;
  EXPECT_EQ(validate(lp)->field, "load.window_samples");
  lp = {};
  lp.time_constant_s = 0.0;
  EXPECT_EQ(validate(lp)->field, "load.time_constant_s");
  EXPECT_THROW(LoadEstimator{lp}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Load estimation

TEST(LoadEstimator, ConstantLatchesTheMeanOfTheWindowAfterLift) {
  const Vector3d hg(0.0, 0.0, -1.0);
  const double W = 24.0, sigma = 0.8;  // per-component force noise [N]
  LoadEstimatorParams lp;
  lp.window_samples = 250;
  const double tol = 2.0 * std::sqrt(2.0) * sigma / std::sqrt(double{250});  // 2 sigma_z / sqrt(N)
  int within = 0;
  const int kSeeds = 40;
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) + 100);
    std::normal_distribution<double> n(0.0, sigma);
    auto noise = [&] { return Vector3d(n(rng), n(rng), n(rng)); };
    LoadEstimator est(lp);
    const Vector3d h = Vector3d(1.0, 0.2, 0.1).normalized();
    // On the table (no weight on the pads): not collecting, so ignored.
    for (int i = 0; i < 300; ++i) est.update(20.0 * h + noise(), -20.0 * h + noise(), hg, 0.002);
    EXPECT_EQ(est.weight_n(), 0.0);
    EXPECT_FALSE(est.latched());
    est.latch();
    // Lifted: the pads carry F_L + F_R = -F_g = -W h_g, split unevenly, plus squeeze and noise.
    for (int i = 0; i < lp.window_samples; ++i) {
      if (i == lp.window_samples - 1) {
        EXPECT_FALSE(est.latched());
      }
      est.update(20.0 * h - 0.3 * W * hg + noise(), -20.0 * h - 0.7 * W * hg + noise(), hg, 0.002);
    }
    EXPECT_TRUE(est.latched());
    EXPECT_FALSE(est.collecting());
    const double w = est.weight_n();
    if (std::abs(w - W) <= tol) ++within;
    EXPECT_LT(std::abs(w - W), 2.5 * tol) << "seed " << seed;  // never far off
    // Held afterwards, whatever the forces do.
    for (int i = 0; i < 100; ++i) est.update(Vector3d::Zero(), Vector3d::Zero(), hg, 0.002);
    EXPECT_EQ(est.weight_n(), w);
  }
  // 2 sigma covers ~95 %: require at least 85 % of the seeds.
  EXPECT_GE(within, (85 * kSeeds) / 100) << within << " of " << kSeeds;
}

TEST(LoadEstimator, OnlineConvergesWithTheConfiguredTimeConstantAndFreezes) {
  const Vector3d hg(0.0, 0.0, -1.0);
  const double W = 30.0, dt = 0.002;
  for (double tau : {0.2, 0.5, 1.0}) {
    LoadEstimatorParams lp;
    lp.mode = LoadEstimatorMode::kOnline;
    lp.time_constant_s = tau;
    LoadEstimator est(lp);
    const Vector3d F = -0.5 * W * hg;
    // Not lifted: frozen.
    for (int i = 0; i < 100; ++i) est.update(F, F, hg, dt);
    EXPECT_EQ(est.weight_n(), 0.0);
    est.set_lifted(true);
    const int n_tau = static_cast<int>(std::lround(tau / dt));
    for (int i = 0; i < n_tau; ++i) est.update(F, F, hg, dt);
    EXPECT_NEAR(est.weight_n(), W * (1.0 - std::exp(-1.0)), 1e-9 * W);  // 63.2 % after one tau
    for (int i = 0; i < 2 * n_tau; ++i) est.update(F, F, hg, dt);
    EXPECT_NEAR(est.weight_n(), W * (1.0 - std::exp(-3.0)), 1e-9 * W);
    // Large acceleration: frozen (the pad forces then include m a).
    const double held = est.weight_n();
    est.set_acceleration(Vector3d(0.0, 2.0, 0.0));
    for (int i = 0; i < 100; ++i) est.update(3.0 * F, 3.0 * F, hg, dt);
    EXPECT_EQ(est.weight_n(), held);
    est.set_acceleration(Vector3d::Zero());
    for (int i = 0; i < 20 * n_tau; ++i) est.update(F, F, hg, dt);
    EXPECT_NEAR(est.weight_n(), W, 1e-6 * W);
  }
}

// ---------------------------------------------------------------------------------------------
// Appendix B: the 1-D model of eq. 8 under the constant-gain law of eq. 24.
//
// State x = [x_L, x_R, x_M, v_M]. Pads are velocity-controlled, x_dot_i = -/+ zK (eta_i - eta_d), and
// eta_i contains c x_dot_i (eq. 8), so each pad velocity solves a scalar implicit equation (eq. 25).

struct Model1D {
  double M = 2.0;     // object mass [kg]
  double k = 2000.0;  // contact stiffness per side [N/m]
  double c = 20.0;    // contact damping per side [N s/m]
  double w = 0.05;    // half-width of the object [m]
  double zK = 4e-4;   // zeta K_f [m/s per N]
  double eta_d = 20.0;
};

using State4 = Eigen::Matrix<double, 4, 1>;

struct Forces1D {
  double eta_L, eta_R, xdot_L, xdot_R;
};

Forces1D forces(const Model1D& m, const State4& x) {
  const double a = m.zK / (1.0 + m.zK * m.c);
  const double xdot_L = -a * (m.k * (x[0] - x[2] + m.w) - m.c * x[3] - m.eta_d);
  const double xdot_R = a * (-m.k * (x[1] - x[2] - m.w) + m.c * x[3] - m.eta_d);
  const double eta_L = m.k * (x[0] - x[2] + m.w) + m.c * (xdot_L - x[3]);
  const double eta_R = -m.k * (x[1] - x[2] - m.w) - m.c * (xdot_R - x[3]);
  return {eta_L, eta_R, xdot_L, xdot_R};
}

State4 rhs(const Model1D& m, const State4& x) {
  const Forces1D f = forces(m, x);
  State4 d;
  d << f.xdot_L, f.xdot_R, x[3], (f.eta_L - f.eta_R) / m.M;
  return d;
}

State4 equilibrium(const Model1D& m) {
  State4 x;
  x << -m.w + m.eta_d / m.k, m.w - m.eta_d / m.k, 0.0, 0.0;
  return x;
}

// Linearisation by central differences of the ODE's right-hand side (independent of eq. 29).
Eigen::Matrix4d state_matrix(const Model1D& m) {
  Eigen::Matrix4d A;
  const State4 x0 = equilibrium(m);
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-4;
    State4 xp = x0, xm = x0;
    xp[j] += h;
    xm[j] -= h;
    A.col(j) = (rhs(m, xp) - rhs(m, xm)) / (2.0 * h);
  }
  return A;
}

// Roots of the quadratic factor of eq. 29 by the quadratic formula.
std::array<std::complex<double>, 2> eq29_roots(const Model1D& m) {
  const double a2 = m.M * (1.0 + m.zK * m.c);
  const double a1 = 2.0 * m.c + m.M * m.k * m.zK;
  const double a0 = 2.0 * m.k;
  const std::complex<double> sq = std::sqrt(std::complex<double>(a1 * a1 - 4.0 * a2 * a0, 0.0));
  return {(-a1 + sq) / (2.0 * a2), (-a1 - sq) / (2.0 * a2)};
}

// The squeeze (common) mode that eq. 29 leaves out: d/dt (x_L - x_R) = -zK k / (1 + zK c) (x_L - x_R) + const.
double squeeze_mode_root(const Model1D& m) { return -m.zK * m.k / (1.0 + m.zK * m.c); }

TEST(AppendixB, Eq29RootsAreStableAndMatchTheStateMatrixEigenvalues) {
  int cases = 0;
  for (double zeta : {1.0, 0.15}) {
    for (double Kf = 1e-5; Kf <= 1.01e-1; Kf *= std::sqrt(10.0)) {
      for (const auto& [k, c, M] : {std::array<double, 3>{2000.0, 20.0, 2.0}, std::array<double, 3>{2e5, 5.0, 0.5},
                                    std::array<double, 3>{500.0, 200.0, 10.0}}) {
        Model1D m;
        m.k = k;
        m.c = c;
        m.M = M;
        m.zK = zeta * Kf;
        const auto roots = eq29_roots(m);
        for (const auto& r : roots) EXPECT_LT(r.real(), 0.0) << "Kf " << Kf;
        Eigen::EigenSolver<Eigen::Matrix4d> es(state_matrix(m));
        ASSERT_EQ(es.info(), Eigen::Success);
        std::array<std::complex<double>, 4> ev;
        for (int i = 0; i < 4; ++i) ev[static_cast<std::size_t>(i)] = es.eigenvalues()[i];
        std::array<bool, 4> used{};
        auto match = [&](std::complex<double> target, double tol) {
          int best = -1;
          double best_d = 1e300;
          for (std::size_t i = 0; i < 4; ++i) {
            if (used[i]) continue;
            const double d = std::abs(ev[i] - target);
            if (d < best_d) best_d = d, best = static_cast<int>(i);
          }
          used[static_cast<std::size_t>(best)] = true;
          return best_d <= tol;
        };
        for (const auto& r : roots) EXPECT_TRUE(match(r, 1e-6 * std::abs(r))) << "Kf " << Kf << " root " << r;
        const double scale = state_matrix(m).cwiseAbs().maxCoeff();
        EXPECT_TRUE(match({0.0, 0.0}, 1e-9 * scale)) << "the zero root (free position), Kf " << Kf;
        const double s = squeeze_mode_root(m);
        EXPECT_TRUE(match({s, 0.0}, 1e-6 * std::abs(s))) << "the squeeze mode, Kf " << Kf;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 2 * 9 * 3);
  // Print the default case for docs/force-control.md.
  Model1D m;
  const auto r = eq29_roots(m);
  std::printf(
      "[AppendixB] M=%.1f kg k=%.0f N/m c=%.0f Ns/m zeta*Kf=%.1e m/s/N: eq.29 roots %.4f%+.4fi, %.4f%+.4fi;"
      " state-matrix extra root (squeeze mode) %.4f, and 0\n",
      m.M, m.k, m.c, m.zK, r[0].real(), r[0].imag(), r[1].real(), r[1].imag(), squeeze_mode_root(m));
}

// RK4 of the 1-D model; returns the decay rate of a signal fitted on its log-envelope.
struct Trace {
  std::vector<double> t, e_L, e_diff, e_sum;
};

Trace simulate(const Model1D& m, double t_end, double dt) {
  Trace tr;
  State4 x = equilibrium(m);
  x[0] += 1e-3;  // left pad 1 mm further in
  x[3] = 0.01;   // object moving
  const int n = static_cast<int>(t_end / dt);
  for (int i = 0; i <= n; ++i) {
    const Forces1D f = forces(m, x);
    tr.t.push_back(i * dt);
    tr.e_L.push_back(f.eta_L - m.eta_d);
    tr.e_diff.push_back(f.eta_L - f.eta_R);
    tr.e_sum.push_back(0.5 * (f.eta_L + f.eta_R) - m.eta_d);
    const State4 k1 = rhs(m, x);
    const State4 k2 = rhs(m, x + 0.5 * dt * k1);
    const State4 k3 = rhs(m, x + 0.5 * dt * k2);
    const State4 k4 = rhs(m, x + dt * k3);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return tr;
}

// Least-squares slope of log|e| over the local maxima of |e| with t in [t0, t1] (the log-envelope;
// for a non-oscillating signal every sample is used).
double envelope_rate(const Trace& tr, const std::vector<double>& e, double t0, double t1) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 1; i + 1 < e.size(); ++i) {
    if (tr.t[i] < t0 || tr.t[i] > t1) continue;
    const double a = std::abs(e[i]);
    const bool peak = a >= std::abs(e[i - 1]) && a >= std::abs(e[i + 1]);
    const bool monotone = (std::abs(e[i - 1]) - a) * (a - std::abs(e[i + 1])) > 0.0;
    if (!(peak || monotone) || a <= 0.0) continue;
    const double y = std::log(a);
    sx += tr.t[i], sy += y, sxx += tr.t[i] * tr.t[i], sxy += tr.t[i] * y;
    ++n;
  }
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST(AppendixB, SimulatedErrorsDecayAtTheRootRates) {
  struct Case {
    double k, c, M, zK;
  };
  for (const Case& cs :
       {Case{2000.0, 20.0, 2.0, 4e-4}, Case{2000.0, 20.0, 2.0, 4e-3}, Case{500.0, 200.0, 10.0, 1e-3}}) {
    Model1D m;
    m.k = cs.k, m.c = cs.c, m.M = cs.M, m.zK = cs.zK;
    const auto r = eq29_roots(m);
    const double s_sq = squeeze_mode_root(m);
    const double s_pi = std::max(r[0].real(), r[1].real());  // slowest root of eq. 29
    const double s_slow = std::max(s_sq, s_pi);              // slowest nonzero root overall
    const double fastest = std::max(std::abs(std::min(r[0].real(), r[1].real())), std::abs(s_sq));
    const double dt = std::min(1e-4, 0.02 / fastest);
    // Simulate until the slowest mode has decayed by e^-12.
    const double t_end = 12.0 / std::abs(s_slow);
    const Trace tr = simulate(m, t_end, dt);
    // Net force (eta_L - eta_R = M a): eq. 29's roots. Fit after the other root has died out
    // (over-damped case) and before round-off.
    const double t_pi0 = r[0].imag() != 0.0 ? 0.0 : 4.0 / std::abs(std::min(r[0].real(), r[1].real()));
    const double rate_pi = envelope_rate(tr, tr.e_diff, t_pi0, t_pi0 + 8.0 / std::abs(s_pi));
    // Common squeeze error: the squeeze mode.
    const double rate_sq = envelope_rate(tr, tr.e_sum, 0.0, 8.0 / std::abs(s_sq));
    // The left pad's own squeeze error: late in the response, the slowest nonzero root.
    const double rate_L = envelope_rate(tr, tr.e_L, 0.5 * t_end, t_end);
    std::printf(
        "[AppendixB] k=%.0f c=%.0f M=%.1f zK=%.1e: eq.29 roots %.3f%+.3fi %.3f%+.3fi, squeeze mode %.4f |"
        " fitted: net-force %.4f (vs %.4f), common squeeze %.4f (vs %.4f), e_L %.4f (vs slowest %.4f)\n",
        m.k, m.c, m.M, m.zK, r[0].real(), r[0].imag(), r[1].real(), r[1].imag(), s_sq, rate_pi, s_pi, rate_sq, s_sq,
        rate_L, s_slow);
    EXPECT_NEAR(rate_pi, s_pi, 0.1 * std::abs(s_pi));
    EXPECT_NEAR(rate_sq, s_sq, 0.1 * std::abs(s_sq));
    EXPECT_NEAR(rate_L, s_slow, 0.1 * std::abs(s_slow));
  }
}

// ---------------------------------------------------------------------------------------------
// Fig. 8: the same 1-D squeeze loop with the robot's dead time and lag, at 500 Hz, using the
// library's squeeze_velocities() with the eq. 7 schedule.

struct Fig8Result {
  double undershoot_n;   // how far the squeeze went below the set-point after the step [N]
  int sign_changes;      // error crossings from > +dead zone to < -dead zone or back
  double error_at_1s_n;  // |e| at t = 1 s [N]
  double iae_late_n_s;   // integral of |e| over [1 s, 6 s] [N s]
  double settle_s;       // last time |e| > 1 N
};

Fig8Result run_fig8(double zeta_f, bool print_trace, double k = 15000.0, double c = 50.0) {
  constexpr double kDt = 0.002;  // 500 Hz
  constexpr int kDelay = 60;     // 120 ms dead time
  constexpr double kLag = 0.05;  // first-order lag of the pad velocity [s]
  constexpr int kSub = 10;       // physics sub-steps per cycle
  const double M = 2.0, w = 0.05;
  SqueezeParams p;
  p.zeta_f = zeta_f;
  p.setpoint_n = 20.0;
  const Vector3d h = Vector3d::UnitX();
  const SqueezeSetpoints sp = squeeze_setpoints(p, h, Vector3d(0.0, 0.0, -1.0), 0.0);
  // Start at rest squeezing 35 N; the set-point steps to 20 N at t = 0 (Fig. 8 starts at +15 N).
  const double eta0 = 35.0;
  double xL = -w + eta0 / k, xR = w - eta0 / k, vL = 0.0, vR = 0.0, xM = 0.0, vM = 0.0;
  std::array<double, kDelay> qL{}, qR{};  // commands in flight
  int head = 0;
  auto contact = [&](double& eL, double& eR) {
    eL = std::max(0.0, k * (xL - xM + w) + c * (vL - vM));
    eR = std::max(0.0, -k * (xR - xM - w) - c * (vR - vM));
  };
  Fig8Result res{0.0, 0, 0.0, 0.0, 0.0};
  int sign = 1;
  const int n = static_cast<int>(12.0 / kDt);
  for (int i = 0; i < n; ++i) {
    const double t = i * kDt;
    double eL = 0, eR = 0;
    contact(eL, eR);
    const SqueezeOutput o = squeeze_velocities(p, sp, eL * h, -eR * h, h);
    const double e = o.e_L_n;
    if (t > 0.0) res.undershoot_n = std::max(res.undershoot_n, -e);
    if (e > p.dead_zone_n && sign < 0) ++res.sign_changes, sign = 1;
    if (e < -p.dead_zone_n && sign > 0) ++res.sign_changes, sign = -1;
    if (std::abs(t - 1.0) < 0.5 * kDt) res.error_at_1s_n = std::abs(e);
    if (t >= 1.0 && t < 6.0) res.iae_late_n_s += std::abs(e) * kDt;
    if (std::abs(e) > 1.0) res.settle_s = t;
    if (print_trace && i % 250 == 0) std::printf("[Fig8] zeta_f=%.2f t=%5.2f e=%7.3f\n", zeta_f, t, e);
    // Dead time: the command issued now reaches the pad kDelay cycles later.
    const double uL = qL[static_cast<std::size_t>(head)], uR = qR[static_cast<std::size_t>(head)];
    qL[static_cast<std::size_t>(head)] = o.v_L_B.x();
    qR[static_cast<std::size_t>(head)] = o.v_R_B.x();
    head = (head + 1) % kDelay;
    const double h_phys = kDt / kSub;
    for (int s = 0; s < kSub; ++s) {  // semi-implicit Euler
      vL += h_phys * (uL - vL) / kLag;
      vR += h_phys * (uR - vR) / kLag;
      xL += h_phys * vL;
      xR += h_phys * vR;
      contact(eL, eR);
      vM += h_phys * (eL - eR) / M;
      xM += h_phys * vM;
    }
  }
  return res;
}

TEST(AppendixB, Fig8ZetaFTrendOnTheDelayedLoop) {
  const std::array<double, 3> zf{0.1, 0.15, 0.2};
  std::array<Fig8Result, 3> r{};
  for (std::size_t i = 0; i < 3; ++i) {
    r[i] = run_fig8(zf[i], false);
    std::printf(
        "[Fig8] zeta_f=%.2f: undershoot %.3f N, sign changes %d, |e(1 s)| %.3f N, IAE[1,6] s %.3f N s,"
        " last |e|>1 N at %.2f s\n",
        zf[i], r[i].undershoot_n, r[i].sign_changes, r[i].error_at_1s_n, r[i].iae_late_n_s, r[i].settle_s);
  }
  for (std::size_t i = 0; i + 1 < 3; ++i) {
    // Larger zeta_f: backs off faster, so more undershoot / oscillation through the dead time.
    EXPECT_LT(r[i].undershoot_n, r[i + 1].undershoot_n) << "zeta_f " << zf[i];
    EXPECT_LE(r[i].sign_changes, r[i + 1].sign_changes) << "zeta_f " << zf[i];
    // Smaller zeta_f: slower back-off, larger error at a fixed time.
    EXPECT_GT(r[i].error_at_1s_n, r[i + 1].error_at_1s_n) << "zeta_f " << zf[i];
  }
}

}  // namespace
}  // namespace dualarm::control
