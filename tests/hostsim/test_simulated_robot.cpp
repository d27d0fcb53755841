// Properties of the simulated HSC plant: the first-order-plus-dead-time response of paper Fig. 3,
// velocity limits, measured dead times, conservation of increments through the FIFO, rejection of
// non-finite writes, link timestamps, deterministic noise and parameter validation.
#include <dualarm/hostsim/simulated_robot.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::hostsim {
namespace {

using control::Arm;
using control::DualArmModel;
using control::joint_index;
using control::JointMeasurement;
using control::kNumJoints;
using control::LinkStatus;
using control::Vector15d;

const DualArmModel& sda10() {
  static const DualArmModel model(control::sda10_params());
  return model;
}

PlantParams constant_params(double dead_time_s) {
  PlantParams p;
  p.dead_time_mode = DeadTimeMode::kConstant;
  p.dead_time_min_s = dead_time_s;
  p.dead_time_max_s = std::max(dead_time_s, 0.150);
  return p;
}

// Writes zero increments for `seconds`; every write must be accepted.
void rest(SimulatedRobot& robot, double seconds) {
  const auto n = static_cast<int>(std::lround(seconds / robot.params().period_s));
  for (int k = 0; k < n; ++k) ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
}

// Time [s] from a single increment written at tick 0 to the first tick at which q_true moves.
double measured_dead_time(SimulatedRobot& robot, int joint, double increment_rad) {
  const Vector15d q0 = robot.q_true();
  Vector15d dq = Vector15d::Zero();
  dq[joint] = increment_rad;
  EXPECT_EQ(robot.write(dq), LinkStatus::kOk);
  const int max_ticks = 2000;
  for (int k = 1; k <= max_ticks; ++k) {
    if (robot.q_true() != q0) return robot.time_s();
    EXPECT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
  }
  return std::numeric_limits<double>::infinity();
}

// Fig. 3: a constant increment on the last wrist joint of the left arm for 3 s, then none.
TEST(SimulatedRobot, Fig3ConstantIncrementIsFirstOrderPlusDeadTime) {
  const PlantParams params;  // kConfiguration, 100..150 ms, tau 50 ms, 2 ms
  const Vector15d q0 = sda10().q_home();
  SimulatedRobot robot(sda10(), params, q0);
  const double dt = params.period_s, tau = params.time_constant_s;
  const double td = robot.dead_time_s();
  ASSERT_GE(td, params.dead_time_min_s);
  ASSERT_LE(td, params.dead_time_max_s);

  const int j = joint_index(Arm::kLeft, 7);
  const double inc = 2e-4;  // [rad/tick] = 0.1 rad/s, well below the joint's velocity limit
  const double slope = inc / dt;
  ASSERT_LT(slope, sda10().velocity_max_rad_s()[j]);
  Vector15d dq = Vector15d::Zero();
  dq[j] = inc;

  const int n_on = static_cast<int>(std::lround(3.0 / dt));
  std::vector<double> q_j{q0[j]};  // q_true[j] after k writes
  for (int k = 0; k < n_on; ++k) {
    ASSERT_EQ(robot.write(dq), LinkStatus::kOk);
    q_j.push_back(robot.q_true()[j]);
    // The wrist roll does not move the wrist centre: the dead time stays what it was.
    ASSERT_DOUBLE_EQ(robot.dead_time_s(), td);
    // The delayed reference holds exactly the increments written at least Td ago.
    const double now = static_cast<double>(k + 1);
    int released = 0;
    for (int w = 0; w <= k; ++w)
      if (static_cast<double>(w) + td / dt <= now + 1e-9) ++released;
    ASSERT_NEAR(robot.q_reference()[j], q0[j] + released * inc, 1e-12) << "tick " << k + 1;
    if (k + 1 < n_on) continue;
    // Lag behind the delayed reference at the end of the ramp: slope * tau (within one increment).
    EXPECT_NEAR(robot.q_reference()[j] - robot.q_true()[j], slope * tau, inc);
  }

  // Nothing moves before the dead time (within one tick) and it moves right after.
  for (int k = 0; k <= n_on; ++k) {
    const double t = k * dt;
    if (t < td - dt) {
      EXPECT_EQ(q_j[static_cast<std::size_t>(k)], q0[j]) << "t = " << t;
    }
    if (t > td + dt) {
      EXPECT_NE(q_j[static_cast<std::size_t>(k)], q0[j]) << "t = " << t;
    }
  }
  // The ramp's slope converges to increment / period (last 0.5 s of the input).
  for (int k = n_on - 250; k <= n_on; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    EXPECT_NEAR((q_j[kk] - q_j[kk - 1]) / dt, slope, 1e-9 * slope) << "tick " << k;
  }
  // Only the commanded joint moved.
  for (int i = 0; i < kNumJoints; ++i) {
    if (i != j) {
      EXPECT_EQ(robot.q_true()[i], q0[i]);
    }
  }

  rest(robot, 2.0);
  EXPECT_NEAR(robot.q_commanded()[j], q0[j] + n_on * inc, 1e-12);
  EXPECT_EQ(robot.q_reference(), robot.q_commanded());
  EXPECT_LT((robot.q_true() - robot.q_commanded()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SimulatedRobot, StepRespectsVelocityLimitsEveryTickAndSettles) {
  const PlantParams params;
  const Vector15d q0 = sda10().q_home();
  SimulatedRobot robot(sda10(), params, q0);
  const Vector15d step_max = sda10().velocity_max_rad_s() * params.period_s;
  Vector15d dq;
  for (int i = 0; i < kNumJoints; ++i) dq[i] = (i % 2 == 0 ? 0.6 : -0.4);
  ASSERT_EQ(robot.write(dq), LinkStatus::kOk);

  Vector15d largest = Vector15d::Zero();
  Vector15d q_prev = robot.q_true();
  for (int k = 0; k < 1500; ++k) {
    ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
    const Vector15d step = (robot.q_true() - q_prev).cwiseAbs();
    for (int i = 0; i < kNumJoints; ++i)
      ASSERT_LE(step[i], step_max[i] * (1.0 + 1e-12)) << "joint " << i << " tick " << k;
    largest = largest.cwiseMax(step);
    q_prev = robot.q_true();
  }
  // The limit was what shaped the response: every joint reached it.
  for (int i = 0; i < kNumJoints; ++i) EXPECT_NEAR(largest[i], step_max[i], 1e-12 * step_max[i]);
  EXPECT_LT((robot.q_true() - (q0 + dq)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(robot.q_commanded(), q0 + dq);
}

TEST(SimulatedRobot, ConstantDeadTimeMeasuredFromResponseEqualsParameter) {
  for (const double td : {0.100, 0.125, 0.150}) {
    SimulatedRobot robot(sda10(), constant_params(td), sda10().q_home());
    EXPECT_DOUBLE_EQ(robot.dead_time_s(), td);
    const double measured = measured_dead_time(robot, joint_index(Arm::kRight, 2), 1e-3);
    EXPECT_NEAR(measured, td, robot.params().period_s + 1e-12) << "Td = " << td;
  }
}

TEST(SimulatedRobot, ConfigurationDeadTimeGrowsWithArmExtension) {
  const PlantParams params;
  SimulatedRobot stretched(sda10(), params, Vector15d::Zero());
  SimulatedRobot home(sda10(), params, sda10().q_home());
  EXPECT_NEAR(stretched.dead_time_s(), params.dead_time_max_s, 1e-12);
  EXPECT_GE(home.dead_time_s(), params.dead_time_min_s);
  EXPECT_LT(home.dead_time_s(), stretched.dead_time_s() - 1e-3);

  // Every configuration within the limits gives Td in [min, max].
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double lowest = params.dead_time_max_s;
  for (int n = 0; n < 2000; ++n) {
    Vector15d q;
    for (int i = 0; i < kNumJoints; ++i)
      q[i] = sda10().lower_rad()[i] + (sda10().upper_rad()[i] - sda10().lower_rad()[i]) * u(rng);
    const double td = home.dead_time_at(q);
    ASSERT_GE(td, params.dead_time_min_s);
    ASSERT_LE(td, params.dead_time_max_s);
    lowest = std::min(lowest, td);
  }
  EXPECT_LT(lowest, 0.5 * (params.dead_time_min_s + params.dead_time_max_s));

  // The response shows the configuration's dead time (a wrist-roll increment leaves Td unchanged).
  const int j = joint_index(Arm::kLeft, 7);
  const double td_stretched = stretched.dead_time_s(), td_home = home.dead_time_s();
  EXPECT_NEAR(measured_dead_time(stretched, j, 1e-3), td_stretched, params.period_s + 1e-12);
  EXPECT_NEAR(measured_dead_time(home, j, 1e-3), td_home, params.period_s + 1e-12);
}

// Random increments while the elbows fold (so Td changes all the time), then rest: nothing lost.
TEST(SimulatedRobot, IncrementsAreConservedWhileDeadTimeChanges) {
  PlantParams params;
  params.dead_time_min_s = 0.05;
  params.dead_time_max_s = 0.5;
  const Vector15d q0 = Vector15d::Zero();
  SimulatedRobot robot(sda10(), params, q0);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector15d sum = Vector15d::Zero();
  double td_lo = robot.dead_time_s(), td_hi = robot.dead_time_s();
  const int n = static_cast<int>(std::lround(2.0 / params.period_s));
  for (int k = 0; k < n; ++k) {
    Vector15d dq;
    for (int i = 0; i < kNumJoints; ++i) dq[i] = 0.5 * sda10().velocity_max_rad_s()[i] * params.period_s * u(rng);
    for (Arm arm : control::kArms) dq[joint_index(arm, 4)] -= 1.5e-3;  // fold 1.5 rad over 2 s
    ASSERT_EQ(robot.write(dq), LinkStatus::kOk);
    sum += dq;
    td_lo = std::min(td_lo, robot.dead_time_s());
    td_hi = std::max(td_hi, robot.dead_time_s());
    ASSERT_LE(robot.queued(), robot.queue_capacity());
  }
  ASSERT_GT(td_hi - td_lo, 20 * params.period_s);  // the test did exercise a varying dead time
  rest(robot, 3.0);
  // Only the zero increments of the last Td are still in flight.
  EXPECT_LE(robot.queued(), static_cast<std::size_t>(std::ceil(robot.dead_time_s() / params.period_s)) + 1U);
  EXPECT_EQ(robot.queue_overflows(), 0U);
  EXPECT_LT((robot.q_commanded() - (q0 + sum)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(robot.q_reference(), robot.q_commanded());
  EXPECT_LT((robot.q_true() - robot.q_commanded()).cwiseAbs().maxCoeff(), 1e-9);
}

// When Td drops, an increment whose own release time has come still waits for its predecessor.
TEST(SimulatedRobot, FifoNeverReordersWhenDeadTimeDrops) {
  PlantParams params;
  params.dead_time_min_s = 0.0;
  params.dead_time_max_s = 1.0;
  params.time_constant_s = 0.01;                             // a short tail, so the fold runs at the velocity limit
  SimulatedRobot robot(sda10(), params, Vector15d::Zero());  // stretched: Td = 1 s
  const double dt = params.period_s;
  const int wrist = joint_index(Arm::kLeft, 7);

  // Fold both elbows; near the end of the fold Td falls faster than real time.
  Vector15d fold = Vector15d::Zero();
  for (Arm arm : control::kArms) fold[joint_index(arm, 4)] = -2.35;
  ASSERT_EQ(robot.write(fold), LinkStatus::kOk);
  double td_prev = robot.dead_time_s();
  while (robot.ticks() < 3000 && td_prev - robot.dead_time_s() <= 1.05 * dt) {
    td_prev = robot.dead_time_s();
    ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
  }
  ASSERT_LT(robot.ticks(), 3000U) << "Td never fell faster than real time";

  // Mark A on the wrist roll now; mark B once its own release time would precede A's.
  Vector15d mark_a = Vector15d::Zero();
  mark_a[wrist] = 0.01;
  const double a_release = static_cast<double>(robot.ticks()) + robot.dead_time_s() / dt;
  ASSERT_EQ(robot.write(mark_a), LinkStatus::kOk);
  Vector15d mark_b = Vector15d::Zero();
  mark_b[wrist] = 0.02;
  double b_release = std::numeric_limits<double>::infinity();
  while (static_cast<double>(robot.ticks()) < a_release && std::isinf(b_release)) {
    const double candidate = static_cast<double>(robot.ticks()) + robot.dead_time_s() / dt;
    if (candidate + 2.0 < a_release) {
      b_release = candidate;
      ASSERT_EQ(robot.write(mark_b), LinkStatus::kOk);
    } else {
      ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
    }
  }
  ASSERT_FALSE(std::isinf(b_release)) << "the fold did not shorten Td fast enough for this test";

  // Past B's own release time and up to A's the wrist roll has not moved; then A and B arrive
  // together.
  while (static_cast<double>(robot.ticks()) + 1.0 < a_release) {
    ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
    ASSERT_EQ(robot.q_reference()[wrist], 0.0) << "tick " << robot.ticks();
    ASSERT_EQ(robot.q_true()[wrist], 0.0) << "tick " << robot.ticks();
  }
  ASSERT_GT(static_cast<double>(robot.ticks()), b_release);
  rest(robot, 0.01);
  EXPECT_DOUBLE_EQ(robot.q_reference()[wrist], 0.03);
  rest(robot, 2.0);
  EXPECT_EQ(robot.q_reference(), robot.q_commanded());
  EXPECT_LT((robot.q_true() - robot.q_commanded()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SimulatedRobot, NonFiniteWriteIsRejectedAndActsAsZeroIncrement) {
  const PlantParams params;
  SimulatedRobot robot(sda10(), params, sda10().q_home());
  SimulatedRobot twin(sda10(), params, sda10().q_home());
  Vector15d dq = Vector15d::Constant(1e-3);
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(robot.write(dq), LinkStatus::kOk);
    ASSERT_EQ(twin.write(dq), LinkStatus::kOk);
  }
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    const Vector15d commanded = robot.q_commanded();
    const std::size_t queued = robot.queued();
    Vector15d bad_dq = Vector15d::Constant(1e-3);
    bad_dq[5] = bad;
    EXPECT_EQ(robot.write(bad_dq), LinkStatus::kRejected);
    ASSERT_EQ(twin.write(Vector15d::Zero()), LinkStatus::kOk);
    EXPECT_EQ(robot.q_commanded(), commanded);
    EXPECT_LE(robot.queued(), queued);
    EXPECT_TRUE(robot.q_true().allFinite());
  }
  EXPECT_EQ(robot.rejected_writes(), 3U);
  // Same as writing zeros: the tick ran and the plant is bit-identical to the twin.
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
    ASSERT_EQ(twin.write(Vector15d::Zero()), LinkStatus::kOk);
    ASSERT_EQ(robot.q_true(), twin.q_true());
  }
  EXPECT_EQ(robot.ticks(), twin.ticks());
  EXPECT_EQ(robot.q_commanded(), twin.q_commanded());
}

TEST(SimulatedRobot, ReadAdvancesOneTickPerWrite) {
  const PlantParams params;
  SimulatedRobot robot(sda10(), params, sda10().q_home());
  JointMeasurement m;
  ASSERT_EQ(robot.read(m), LinkStatus::kOk);
  EXPECT_EQ(m.t_ns, 0);
  EXPECT_EQ(m.sequence, 0U);
  EXPECT_EQ(m.q_rad, sda10().q_home());
  for (std::int64_t k = 1; k <= 3000; ++k) {
    const LinkStatus s = robot.write(k % 7 == 0 ? Vector15d::Constant(std::nan("")) : Vector15d::Constant(1e-5));
    EXPECT_EQ(s, k % 7 == 0 ? LinkStatus::kRejected : LinkStatus::kOk);
    ASSERT_EQ(robot.read(m), LinkStatus::kOk);
    ASSERT_EQ(m.t_ns, k * 2'000'000);
    ASSERT_EQ(m.sequence, static_cast<std::uint32_t>(k));
    ASSERT_EQ(robot.ticks(), static_cast<std::uint64_t>(k));
    ASSERT_DOUBLE_EQ(robot.time_s(), static_cast<double>(k) * params.period_s);
    JointMeasurement again;
    ASSERT_EQ(robot.read(again), LinkStatus::kOk);
    ASSERT_EQ(again.q_rad, m.q_rad);
    ASSERT_EQ(again.sequence, m.sequence);
  }
}

// With assertions on (dev/asan presets) Eigen aborts on any heap allocation while disallowed.
TEST(SimulatedRobot, CycleMakesNoEigenHeapAllocation) {
  PlantParams params;
  params.noise_std_rad = 1e-4;
  SimulatedRobot robot(sda10(), params, sda10().q_home());
  JointMeasurement m;
  const Vector15d dq = Vector15d::Constant(1e-4);
  Vector15d bad = dq;
  bad[0] = std::nan("");
  Eigen::internal::set_is_malloc_allowed(false);
  int ok = 0;
  for (int k = 0; k < 1000; ++k) {
    ok += robot.read(m) == LinkStatus::kOk ? 1 : 0;
    ok += robot.write(k % 100 == 0 ? bad : dq) != LinkStatus::kError ? 1 : 0;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ok, 2000);
}

// Measured sequence of a noisy plant driven by seeded random increments.
std::vector<Vector15d> noisy_run(std::uint64_t seed, double noise_std_rad, std::vector<Vector15d>* truth = nullptr) {
  PlantParams params;
  params.noise_std_rad = noise_std_rad;
  params.seed = seed;
  SimulatedRobot robot(sda10(), params, sda10().q_home());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  std::vector<Vector15d> measured;
  JointMeasurement m;
  for (int k = 0; k < 2000; ++k) {
    Vector15d dq;
    for (int i = 0; i < kNumJoints; ++i) dq[i] = u(rng);
    EXPECT_EQ(robot.write(dq), LinkStatus::kOk);
    EXPECT_EQ(robot.read(m), LinkStatus::kOk);
    measured.push_back(m.q_rad);
    if (truth) truth->push_back(robot.q_true());
  }
  return measured;
}

TEST(SimulatedRobot, NoiseIsDeterministicPerSeedAndGaussian) {
  const double sigma = 1e-3;
  std::vector<Vector15d> truth;
  const auto a = noisy_run(11, sigma, &truth);
  const auto b = noisy_run(11, sigma);
  const auto c = noisy_run(12, sigma);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vector15d)), 0);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int i = 0; i < kNumJoints; ++i) differ += a[k][i] != c[k][i] ? 1U : 0U;
  EXPECT_EQ(differ, a.size() * kNumJoints);

  // The residual is zero-mean with the requested standard deviation (N = 30000 samples).
  double sum = 0.0, sum_sq = 0.0, n = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int i = 0; i < kNumJoints; ++i) {
      const double e = a[k][i] - truth[k][i];
      sum += e;
      sum_sq += e * e;
      n += 1.0;
    }
  const double mean = sum / n;
  const double std_dev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(std_dev, sigma, 0.03 * sigma);
}

TEST(SimulatedRobot, ZeroNoiseReadsTruthExactly) {
  std::vector<Vector15d> truth;
  const auto measured = noisy_run(5, 0.0, &truth);
  for (std::size_t k = 0; k < measured.size(); ++k) ASSERT_EQ(measured[k], truth[k]) << "tick " << k;
}

struct InvalidCase {
  const char* field;
  std::function<void(PlantParams&)> mutate;
};

TEST(SimulatedRobot, EachInvalidParameterIsRejectedByName) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::vector<InvalidCase> cases = {
      {"period_s", [](PlantParams& p) { p.period_s = 0.0; }},
      {"period_s", [](PlantParams& p) { p.period_s = -0.002; }},
      {"period_s", [=](PlantParams& p) { p.period_s = kNaN; }},
      {"period_s", [](PlantParams& p) { p.period_s = 1.5; }},
      {"period_s", [](PlantParams& p) { p.period_s = 1e-6; }},  // FIFO too long for Td_max
      {"dead_time_min_s", [](PlantParams& p) { p.dead_time_min_s = -0.01; }},
      {"dead_time_min_s", [](PlantParams& p) { p.dead_time_min_s = 1.01; }},
      {"dead_time_min_s", [=](PlantParams& p) { p.dead_time_min_s = kNaN; }},
      {"dead_time_max_s", [](PlantParams& p) { p.dead_time_max_s = 1.01; }},
      {"dead_time_max_s", [=](PlantParams& p) { p.dead_time_max_s = kInf; }},
      {"dead_time_max_s", [](PlantParams& p) { p.dead_time_max_s = 0.099; }},  // < min
      {"dead_time_mode", [](PlantParams& p) { p.dead_time_mode = static_cast<DeadTimeMode>(7); }},
      {"time_constant_s", [](PlantParams& p) { p.time_constant_s = 0.0; }},
      {"time_constant_s", [](PlantParams& p) { p.time_constant_s = -0.05; }},
      {"time_constant_s", [=](PlantParams& p) { p.time_constant_s = kNaN; }},
      {"noise_std_rad", [](PlantParams& p) { p.noise_std_rad = -1e-4; }},
      {"noise_std_rad", [=](PlantParams& p) { p.noise_std_rad = kInf; }},
  };
  EXPECT_FALSE(validate(PlantParams{}).has_value());
  for (const auto& c : cases) {
    PlantParams p;
    c.mutate(p);
    const auto e = validate(p);
    ASSERT_TRUE(e.has_value()) << c.field;
    EXPECT_EQ(e->field, c.field);
    try {
      SimulatedRobot robot(sda10(), p, sda10().q_home());
      ADD_FAILURE() << "constructed with invalid " << c.field;
    } catch (const std::invalid_argument& ex) {
      EXPECT_EQ(std::string(ex.what()).rfind(c.field, 0), 0U) << ex.what();
    }
  }

  // Boundaries are valid: zero dead time and one second.
  PlantParams edge;
  edge.dead_time_min_s = 0.0;
  edge.dead_time_max_s = 1.0;
  EXPECT_FALSE(validate(edge).has_value());
  SimulatedRobot robot(sda10(), edge, sda10().q_home());
  EXPECT_GE(robot.queue_capacity(), 501U);

  Vector15d bad_q0 = sda10().q_home();
  bad_q0[3] = std::nan("");
  try {
    SimulatedRobot bad(sda10(), PlantParams{}, bad_q0);
    ADD_FAILURE() << "constructed with a non-finite q0";
  } catch (const std::invalid_argument& ex) {
    EXPECT_EQ(std::string(ex.what()).rfind("q0_rad", 0), 0U) << ex.what();
  }
}

// With Td = 0 an increment enters the first-order filter in the tick it is written.
TEST(SimulatedRobot, ZeroDeadTimeIsPlainFirstOrder) {
  PlantParams params = constant_params(0.0);
  SimulatedRobot robot(sda10(), params, Vector15d::Zero());
  Vector15d dq = Vector15d::Zero();
  dq[0] = 1e-3;
  ASSERT_EQ(robot.write(dq), LinkStatus::kOk);
  const double alpha = 1.0 - std::exp(-params.period_s / params.time_constant_s);
  EXPECT_NEAR(robot.q_true()[0], alpha * 1e-3, 1e-15);
  ASSERT_EQ(robot.write(Vector15d::Zero()), LinkStatus::kOk);
  EXPECT_NEAR(robot.q_true()[0], 1e-3 * (1.0 - std::exp(-2.0 * params.period_s / params.time_constant_s)), 1e-15);
}

}  // namespace
}  // namespace dualarm::hostsim
