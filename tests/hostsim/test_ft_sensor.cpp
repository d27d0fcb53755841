// Properties of the wrist F/T sensor model: the moment shift from the pad to the sensor, the
// tool's weight, quantisation, per-axis saturation, noise statistics and seed determinism,
// sample-and-hold at 7 kHz against the 2 ms cycle, bias and the stale fault.
#include <dualarm/hostsim/ft_sensor.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace dualarm::hostsim {
namespace {

using control::Matrix3d;
using control::Transform;
using control::Vector3d;
using control::Vector6d;

// Exact model: no noise, a negligible quantum, no tool mass.
FtSensorParams ideal_params() {
  FtSensorParams p;
  p.noise_force_n = 0;
  p.noise_torque_nm = 0;
  p.resolution_force_n = 1e-12;
  p.resolution_torque_nm = 1e-12;
  p.tool_mass_kg = 0;
  return p;
}

Transform tilted_sensor() {
  const Matrix3d R = (Eigen::AngleAxisd(0.7, Vector3d::UnitZ()) * Eigen::AngleAxisd(-1.1, Vector3d::UnitX()) *
                      Eigen::AngleAxisd(0.3, Vector3d::UnitY()))
                         .toRotationMatrix();
  return {R, Vector3d(0.5, 0.3, 1.1)};
}

Vector6d wrench(const Vector3d& tau, const Vector3d& f) {
  Vector6d w;
  w << tau, f;
  return w;
}

constexpr std::int64_t kCycleNs = 2'000'000;

TEST(FtSensor, PureForceAtThePadShowsAsMomentAboutTheSensor) {
  const FtSensorParams p = ideal_params();
  FtSensorModel s(p);
  const Transform X_BS = tilted_sensor();
  const Vector3d f_B(12.0, -30.0, 7.5);
  s.update(wrench(Vector3d::Zero(), f_B), X_BS, kCycleNs);
  const Vector3d f_S = X_BS.R.transpose() * f_B;
  EXPECT_LT((s.latest().wrench_S.tail<3>() - f_S).norm(), 1e-9);
  EXPECT_LT((s.latest().wrench_S.head<3>() - p.X_ST.p.cross(f_S)).norm(), 1e-9);
  // Two ways: the same force at the pad point, moment taken about S in B, then rotated.
  const Vector3d p_BT = (X_BS * p.X_ST).p;
  const Vector3d tau_S = X_BS.R.transpose() * (p_BT - X_BS.p).cross(f_B);
  EXPECT_LT((s.latest().wrench_S.head<3>() - tau_S).norm(), 1e-9);
  // A pure couple passes unchanged (rotated).
  FtSensorModel c(p);
  const Vector3d tau_B(0.3, -0.2, 0.9);
  c.update(wrench(tau_B, Vector3d::Zero()), X_BS, kCycleNs);
  EXPECT_LT((c.latest().wrench_S.head<3>() - X_BS.R.transpose() * tau_B).norm(), 1e-9);
}

TEST(FtSensor, ToolWeightShowsRotatedIntoTheSensorFrame) {
  FtSensorParams p = ideal_params();
  p.tool_mass_kg = 0.12;
  FtSensorModel s(p);
  const Transform X_BS = tilted_sensor();
  s.update(Vector6d::Zero(), X_BS, kCycleNs);
  const Vector3d g_S = X_BS.R.transpose() * Vector3d(0, 0, -9.81 * 0.12);
  EXPECT_LT((s.latest().wrench_S.tail<3>() - g_S).norm(), 1e-9);
  EXPECT_NEAR(s.latest().wrench_S.tail<3>().norm(), 0.12 * 9.81, 1e-9);
  EXPECT_LT((s.latest().wrench_S.head<3>() - p.p_SCm_S.cross(g_S)).norm(), 1e-9);
  // Sensor pointing down (z_S = -z_B): the weight reads +m g along z_S.
  FtSensorModel d(p);
  d.update(Vector6d::Zero(), {Eigen::AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix(), Vector3d::Zero()},
           kCycleNs);
  EXPECT_NEAR(d.latest().wrench_S[5], 0.12 * 9.81, 1e-9);
}

TEST(FtSensor, QuantisesToTheResolution) {
  FtSensorParams p = ideal_params();
  p.resolution_force_n = 1.0 / 16;
  p.resolution_torque_nm = 1.0 / 752;
  FtSensorModel s(p);
  const Transform I = Transform::identity();
  std::int64_t t = 0;
  for (double f = -1.0; f <= 1.0; f += 0.0137) {
    t += kCycleNs;
    s.update(wrench(Vector3d(f / 100, 0, 0), Vector3d(f, 0, 0)), I, t);
    const Vector6d y = s.latest().wrench_S;
    EXPECT_NEAR(y[3], std::round(f * 16) / 16, 1e-12);
    EXPECT_LE(std::abs(y[3] - f), 1.0 / 32 + 1e-12);
    EXPECT_NEAR(y[0] * 752, std::round(y[0] * 752), 1e-9);
    EXPECT_LE(std::abs(y[0] - (f / 100 + p.X_ST.p.cross(Vector3d(f, 0, 0))[0])), 0.5 / 752 + 1e-12);
  }
  // A step below half a quantum reads zero.
  FtSensorModel z(p);
  z.update(wrench(Vector3d::Zero(), Vector3d(0.03, 0, 0)), I, kCycleNs);
  EXPECT_EQ(z.latest().wrench_S[3], 0.0);
}

TEST(FtSensor, SaturatesPerAxisAndFlagsIt) {
  FtSensorParams p = ideal_params();
  p.X_ST.p.setZero();  // no moment shift: axes tested one at a time
  FtSensorModel s(p);
  const Transform I = Transform::identity();
  s.update(wrench(Vector3d::Zero(), Vector3d(100, -200, 500)), I, 1 * kCycleNs);
  EXPECT_FALSE(s.latest().saturated);  // fz 500 < 580
  s.update(wrench(Vector3d::Zero(), Vector3d(400, -200, 0)), I, 2 * kCycleNs);
  EXPECT_TRUE(s.latest().saturated);
  EXPECT_NEAR(s.latest().wrench_S[3], 290, 1e-9);
  EXPECT_NEAR(s.latest().wrench_S[4], -200, 1e-9);  // the other axes untouched
  s.update(wrench(Vector3d::Zero(), Vector3d(0, -300, -700)), I, 3 * kCycleNs);
  EXPECT_TRUE(s.latest().saturated);
  EXPECT_NEAR(s.latest().wrench_S[4], -290, 1e-9);
  EXPECT_NEAR(s.latest().wrench_S[5], -580, 1e-9);
  // Torque: a couple of 12 N m about z.
  s.update(wrench(Vector3d(0, 0, -12), Vector3d::Zero()), I, 4 * kCycleNs);
  EXPECT_TRUE(s.latest().saturated);
  EXPECT_NEAR(s.latest().wrench_S[2], -10, 1e-9);
  s.update(wrench(Vector3d(0, 0, 9.9), Vector3d::Zero()), I, 5 * kCycleNs);
  EXPECT_FALSE(s.latest().saturated);
  // With the pad 59.3 mm out, 200 N sideways is 11.9 N m at the sensor: the torque saturates.
  FtSensorModel shifted(ideal_params());
  shifted.update(wrench(Vector3d::Zero(), Vector3d(0, -200, 0)), I, kCycleNs);
  EXPECT_TRUE(shifted.latest().saturated);
  EXPECT_NEAR(shifted.latest().wrench_S[0], 10, 1e-9);
}

TEST(FtSensor, NoiseStatisticsAndSeedDeterminism) {
  FtSensorParams p = ideal_params();
  p.noise_force_n = 0.06;
  p.noise_torque_nm = 0.0015;
  FtSensorModel s(p);
  const int n = 20000;
  Vector6d sum = Vector6d::Zero(), sum2 = Vector6d::Zero();
  double cross = 0.0;
  for (int k = 1; k <= n; ++k) {
    s.update(Vector6d::Zero(), Transform::identity(), s.sample_time_ns(k));
    const Vector6d y = s.latest().wrench_S;
    sum += y;
    sum2 += y.cwiseProduct(y);
    cross += y[3] * y[4];
  }
  for (int i = 0; i < 6; ++i) {
    const double sigma = i < 3 ? 0.0015 : 0.06;
    const double mean = sum[i] / n;
    const double sd = std::sqrt(sum2[i] / n - mean * mean);
    EXPECT_LT(std::abs(mean), 4 * sigma / std::sqrt(n)) << i;
    EXPECT_NEAR(sd, sigma, 0.03 * sigma) << i;
  }
  EXPECT_LT(std::abs(cross / n), 4 * 0.06 * 0.06 / std::sqrt(n));  // axes independent

  // Same seed, same calls: bit-identical; another seed: different. Default parameters.
  const auto run = [](std::uint64_t seed) {
    FtSensorParams q;
    q.seed = seed;
    FtSensorModel m(q);
    std::vector<Vector6d> out;
    for (int k = 1; k <= 200; ++k) {
      m.update(wrench(Vector3d(0.1, 0, 0), Vector3d(3, -20, 5)), tilted_sensor(), k * kCycleNs);
      out.push_back(m.latest().wrench_S);
    }
    return out;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(FtSensor, SamplesAt7kHzAndHoldsBetweenSamples) {
  FtSensorModel s(ideal_params());
  const Transform I = Transform::identity();
  EXPECT_EQ(s.latest().sequence, 0U);  // nothing yet
  const double period_ns = 1e9 / 7000;
  std::uint32_t seq = 0;
  for (int c = 1; c <= 100; ++c) {
    const std::int64_t t = c * kCycleNs;
    s.update(wrench(Vector3d::Zero(), Vector3d(c, 0, 0)), I, t);
    const FtSample& y = s.latest();
    EXPECT_LE(y.t_ns, t);
    EXPECT_GT(static_cast<double>(y.t_ns), static_cast<double>(t) - period_ns);
    if (c > 1) {
      EXPECT_EQ(y.sequence - seq, 14U);  // 2 ms at 7 kHz = 14 samples
    }
    seq = y.sequence;
    EXPECT_EQ(y.t_ns, s.sample_time_ns(y.sequence - 1));
  }
  // Inside one sample period: held, even with new input.
  const FtSample held = s.latest();
  const std::int64_t t0 = 100 * kCycleNs;
  s.update(wrench(Vector3d::Zero(), Vector3d(-50, 0, 0)), I, t0 + 50'000);
  EXPECT_EQ(s.latest().sequence, held.sequence);
  EXPECT_EQ(s.latest().wrench_S, held.wrench_S);
  s.update(wrench(Vector3d::Zero(), Vector3d(-50, 0, 0)), I, t0 + 150'000);
  EXPECT_EQ(s.latest().sequence, held.sequence + 1);
  EXPECT_EQ(s.latest().t_ns, s.sample_time_ns(held.sequence));
  EXPECT_NEAR(s.latest().wrench_S[3], -50, 1e-9);
  // Sample instants are round(k 1e9 / 7000) ns: 7000 of them per second.
  EXPECT_EQ(s.sample_time_ns(7000), 1'000'000'000);
  EXPECT_EQ(s.sample_time_ns(1), 142'857);
}

TEST(FtSensor, BiasAddsAndStaleFreezes) {
  FtSensorModel s(ideal_params());
  const Transform I = Transform::identity();
  Vector6d bias;
  bias << 0.01, -0.02, 0.03, 1.5, -2.5, 4.0;
  s.set_bias(bias);
  s.update(Vector6d::Zero(), I, kCycleNs);
  EXPECT_LT((s.latest().wrench_S - bias).norm(), 1e-9);
  s.set_stale(true);
  const FtSample frozen = s.latest();
  for (int c = 2; c < 10; ++c) s.update(wrench(Vector3d::Zero(), Vector3d(9, 9, 9)), I, c * kCycleNs);
  EXPECT_EQ(s.latest().sequence, frozen.sequence);
  EXPECT_EQ(s.latest().t_ns, frozen.t_ns);
  EXPECT_EQ(s.latest().wrench_S, frozen.wrench_S);
  s.set_stale(false);
  s.update(wrench(Vector3d::Zero(), Vector3d(9, 9, 9)), I, 10 * kCycleNs);
  EXPECT_EQ(s.latest().sequence, 141U);  // resumes at the current instant: k = 140
  EXPECT_NEAR(s.latest().wrench_S[3], 9 + 1.5, 1e-9);
}

TEST(FtSensor, RejectsBadParameters) {
  FtSensorParams p;
  p.range_force_xy_n = 0;
  EXPECT_EQ(validate(p)->field, "range_force_xy_n");
  EXPECT_THROW(FtSensorModel{p}, std::invalid_argument);
  p = FtSensorParams{};
  p.noise_force_n = -1;
  EXPECT_EQ(validate(p)->field, "noise_force_n");
  p = FtSensorParams{};
  p.X_ST.R(0, 0) = 2;
  EXPECT_EQ(validate(p)->field, "X_ST.R");
  p = FtSensorParams{};
  p.sample_rate_hz = std::nan("");
  EXPECT_EQ(validate(p)->field, "sample_rate_hz");
  EXPECT_EQ(validate(FtSensorParams{}), std::nullopt);
}

}  // namespace
}  // namespace dualarm::hostsim
