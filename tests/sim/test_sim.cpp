// Closed-loop invariants of `dualarm sim` (run_sim in lockstep, quiet) and of the control cycle's
// guards (ControlCycle against the simulated robot or small RobotLink doubles):
//  - the default and random reachable targets converge through the 100-150 ms dead time;
//  - no sustained oscillation (a detector that is shown to flag an over-gained loop);
//  - lockstep logs are bit-identical for a seed, complete (one row per cycle) and consistent with
//    the summary;
//  - NaN never reaches the robot; a stale link faults after exactly stale_cycles_max + 1 cycles.
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/firmware/executive.hpp>
#include <dualarm/sim/reach_sim.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <Eigen/SVD>

#include "../support/cycles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::sim;
using namespace dualarm::tools;
namespace {

using control::Arm;
using control::kArms;
using control::kNumJoints;
using control::Vector15d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const control::DualArmModel& sda10() {
  static const control::DualArmModel model(control::sda10_params());
  return model;
}

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "dualarm_test_sim_" + name + ".csv"; }

SimOptions quiet_options(const control::TaskTarget& target) {
  SimOptions o;
  o.target = target;
  o.progress = nullptr;
  o.realtime = false;
  return o;
}

control::TaskTarget target_at(const Vector15d& q) {
  control::KinematicsData kin;
  control::forward_kinematics(sda10(), q, kin);
  control::TaskTarget t;
  t.X_BT = kin.X_BT;
  return t;
}

// --- CSV -----------------------------------------------------------------------------------------

std::string read_file(const std::string& path) {
  std::string text;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    ADD_FAILURE() << "cannot open " << path;
    return text;
  }
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return text;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double value(std::size_t row, int col) const { return std::stod(rows[row][static_cast<std::size_t>(col)]); }
  std::vector<double> series(const std::string& name) const {
    const int c = column(name);
    std::vector<double> v;
    v.reserve(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) v.push_back(value(r, c));
    return v;
  }
};

Csv read_csv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) csv.header = split(line);
  while (std::getline(in, line)) csv.rows.push_back(split(line));
  return csv;
}

// --- random reachable targets --------------------------------------------------------------------

// The home pose perturbed (torso +-0.2 rad, arm joints +-0.25 rad), kept when the Jacobian's smallest
// singular value is > 0.05 and every joint is inside its limits by 10 deg.
Vector15d random_reachable_q(std::uint64_t seed) {
  const auto& model = sda10();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> torso(-0.2, 0.2), arm(-0.25, 0.25);
  const double inset = 10.0 * std::numbers::pi / 180.0;
  for (;;) {
    Vector15d q = model.q_home();
    q[0] += torso(rng);
    for (int i = 1; i < kNumJoints; ++i) q[i] += arm(rng);
    if ((q - model.lower_rad()).minCoeff() < inset || (model.upper_rad() - q).minCoeff() < inset) continue;
    control::KinematicsData kin;
    control::forward_kinematics(model, q, kin);
    if (Eigen::JacobiSVD<control::Matrix12x15d>(kin.J).singularValues().minCoeff() > 0.05) return q;
  }
}

// --- oscillation detector ------------------------------------------------------------------------

// After the position error of an arm first drops below `near_m`, it must never rise more than
// `jitter_m` above its running minimum. A loop that overshoots and comes back, or rings, fails this;
// so does one that never gets within `near_m`.
struct MonotoneCheck {
  bool reached = false;
  double worst_rise_m = 0.0;
  std::size_t worst_row = 0;
  bool flagged(double jitter_m) const { return !reached || worst_rise_m > jitter_m; }
};

MonotoneCheck check_monotone_after(const std::vector<double>& err, double near_m) {
  MonotoneCheck c;
  double running_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < err.size(); ++i) {
    if (!c.reached && err[i] < near_m) c.reached = true;
    if (!c.reached) continue;
    running_min = std::min(running_min, err[i]);
    if (err[i] - running_min > c.worst_rise_m) {
      c.worst_rise_m = err[i] - running_min;
      c.worst_row = i;
    }
  }
  return c;
}

// --- convergence ---------------------------------------------------------------------------------

TEST(Sim, DefaultTargetConvergesWithTheDefaultPlant) {
  const auto& model = sda10();
  SimOptions o = quiet_options(default_target(model));
  ASSERT_EQ(o.plant.dead_time_mode, hostsim::DeadTimeMode::kConfiguration);
  ASSERT_EQ(o.plant.dead_time_min_s, 0.100);
  ASSERT_EQ(o.plant.dead_time_max_s, 0.150);
  const SimSummary s = run_sim(model, o);
  EXPECT_EQ(s.fault, "none");
  EXPECT_TRUE(s.converged);
  for (const ArmResult& a : s.final_error) {
    EXPECT_LE(a.position_error_m, 1e-3);
    EXPECT_LE(a.rotation_error_rad, 0.01);
  }
  EXPECT_GE(s.time_to_converge_s, 0.0);
  EXPECT_LT(s.time_to_converge_s, 10.0);
  std::printf("[sim] default target: converged at %.3f s (%llu cycles)\n", s.time_to_converge_s,
              static_cast<unsigned long long>(s.cycles));
}

struct PlantCase {
  const char* name;
  hostsim::DeadTimeMode mode;
  double dead_time_min_s;
};
void PrintTo(const PlantCase& c, std::ostream* os) { *os << c.name; }

class RandomTargets : public ::testing::TestWithParam<PlantCase> {};

TEST_P(RandomTargets, AllConvergeWithin20s) {
  const auto& model = sda10();
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SimOptions o = quiet_options(target_at(random_reachable_q(seed)));
    o.plant.dead_time_mode = GetParam().mode;
    o.plant.dead_time_min_s = GetParam().dead_time_min_s;
    o.max_duration_s = 21.0;  // room for the 1 s settle after entering tolerance at 20 s
    o.settle_s = 1.0;
    const SimSummary s = run_sim(model, o);
    EXPECT_EQ(s.fault, "none") << "seed " << seed;
    EXPECT_TRUE(s.converged) << "seed " << seed << ": final errors " << s.final_error[0].position_error_m << " m, "
                             << s.final_error[1].position_error_m << " m";
    EXPECT_GE(s.time_to_converge_s, 0.0) << "seed " << seed;
    EXPECT_LE(s.time_to_converge_s, 20.0) << "seed " << seed;
    for (const ArmResult& a : s.final_error) {
      EXPECT_LE(a.position_error_m, o.tolerance_position_m) << "seed " << seed;
      EXPECT_LE(a.rotation_error_rad, o.tolerance_rotation_rad) << "seed " << seed;
    }
    worst = std::max(worst, s.time_to_converge_s);
  }
  std::printf("[sim] %s: 20 random targets, slowest converged at %.3f s\n", GetParam().name, worst);
}

INSTANTIATE_TEST_SUITE_P(DeadTimes, RandomTargets,
                         ::testing::Values(PlantCase{"constant_100ms", hostsim::DeadTimeMode::kConstant, 0.100},
                                           PlantCase{"constant_150ms", hostsim::DeadTimeMode::kConstant, 0.150},
                                           PlantCase{"configuration", hostsim::DeadTimeMode::kConfiguration, 0.100}),
                         [](const ::testing::TestParamInfo<PlantCase>& case_info) {
                           return std::string(case_info.param.name);
                         });

// --- oscillation ---------------------------------------------------------------------------------

struct OscillationResult {
  SimSummary summary;
  std::array<MonotoneCheck, 2> arms{};
};

OscillationResult run_and_check(const SimOptions& base, const std::string& name) {
  SimOptions o = base;
  o.log_path = temp_path(name);
  OscillationResult r;
  r.summary = run_sim(sda10(), o);
  const Csv csv = read_csv(o.log_path);
  std::remove(o.log_path.c_str());
  r.arms[0] = check_monotone_after(csv.series("pos_err_l_m"), 5e-3);
  r.arms[1] = check_monotone_after(csv.series("pos_err_r_m"), 5e-3);
  return r;
}

TEST(Sim, NoSustainedOscillationAfterConvergence) {
  const auto& model = sda10();
  std::vector<control::TaskTarget> targets{default_target(model)};
  for (std::uint64_t seed : {3u, 11u, 17u}) targets.push_back(target_at(random_reachable_q(seed)));
  for (hostsim::DeadTimeMode mode : {hostsim::DeadTimeMode::kConfiguration, hostsim::DeadTimeMode::kConstant}) {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      SimOptions o = quiet_options(targets[t]);
      o.plant.dead_time_mode = mode;
      o.plant.dead_time_min_s = mode == hostsim::DeadTimeMode::kConstant ? 0.150 : 0.100;
      o.settle_s = 5.0;
      const OscillationResult r = run_and_check(o, "oscillation");
      EXPECT_TRUE(r.summary.converged) << "target " << t;
      EXPECT_LE(r.summary.max_error_after_converge_m, o.tolerance_position_m);
      for (int a = 0; a < 2; ++a) {
        const MonotoneCheck& c = r.arms[static_cast<std::size_t>(a)];
        EXPECT_TRUE(c.reached) << "target " << t << " arm " << a;
        EXPECT_LE(c.worst_rise_m, 1e-5) << "target " << t << " arm " << a << " at row " << c.worst_row;
      }
      std::printf("[oscillation] target %zu %s: worst rise after 5 mm: L %.2e m, R %.2e m\n", t,
                  mode == hostsim::DeadTimeMode::kConstant ? "150 ms" : "configuration", r.arms[0].worst_rise_m,
                  r.arms[1].worst_rise_m);
    }
  }
}

TEST(Sim, OscillationDetectorFlagsAnOverGainedLoop) {
  // The test of the test: K = 15 1/s against 100-150 ms of dead time (K Td > pi/2) must ring or
  // diverge, and the detector above must say so.
  SimOptions o = quiet_options(default_target(sda10()));
  o.cycle.control.gain_position_1_s = 15.0;
  o.cycle.control.gain_rotation_1_s = 15.0;
  o.settle_s = 5.0;
  o.max_duration_s = 15.0;
  const OscillationResult r = run_and_check(o, "oscillation_high_gain");
  std::printf("[oscillation] K = 15: converged %d, reached 5 mm L %d R %d, worst rise L %.2e m R %.2e m\n",
              r.summary.converged ? 1 : 0, r.arms[0].reached ? 1 : 0, r.arms[1].reached ? 1 : 0, r.arms[0].worst_rise_m,
              r.arms[1].worst_rise_m);
  EXPECT_TRUE(r.arms[0].flagged(1e-5) || r.arms[1].flagged(1e-5));
  EXPECT_FALSE(r.summary.converged);
  // Sanity: the nominal gains on the same scenario pass the same detector.
  SimOptions nominal = o;
  nominal.cycle.control = CycleOptions{}.control;
  const OscillationResult n = run_and_check(nominal, "oscillation_nominal");
  EXPECT_FALSE(n.arms[0].flagged(1e-5) || n.arms[1].flagged(1e-5));
}

// --- logs ----------------------------------------------------------------------------------------

TEST(Sim, LockstepLogsAreBitIdenticalForASeed) {
  SimOptions o = quiet_options(default_target(sda10()));
  o.plant.noise_std_rad = 1e-5;
  o.max_duration_s = 3.0;
  o.settle_s = 100.0;  // run the full 3 s
  auto run_to = [&](std::uint64_t seed, const std::string& name) {
    SimOptions p = o;
    p.plant.seed = seed;
    p.log_path = temp_path(name);
    const SimSummary s = run_sim(sda10(), p);
    EXPECT_EQ(s.fault, "none");
    std::string text = read_file(p.log_path);
    std::remove(p.log_path.c_str());
    return text;
  };
  const std::string a = run_to(7, "det_a");
  const std::string b = run_to(7, "det_b");
  const std::string c = run_to(8, "det_c");
  ASSERT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b) << "same seed, different logs";
  EXPECT_FALSE(a == c) << "different seeds, identical logs";
  EXPECT_EQ(a.substr(0, a.find('\n')), c.substr(0, c.find('\n')));  // same header
}

TEST(Sim, TelemetryHasOneCompleteRowPerCycleAndMatchesTheSummary) {
  const auto& model = sda10();
  SimOptions o = quiet_options(default_target(model));
  o.settle_s = 16.0;  // > 8192 rows: the ring fills and lockstep back-pressure must keep every row
  o.max_duration_s = 40.0;
  o.log_path = temp_path("telemetry");
  const SimSummary s = run_sim(model, o);
  const Csv csv = read_csv(o.log_path);
  std::remove(o.log_path.c_str());
  ASSERT_TRUE(s.converged);
  ASSERT_GT(s.cycles, kTelemetryCapacity);
  EXPECT_EQ(s.telemetry_dropped, 0u);
  EXPECT_EQ(s.telemetry_written, s.cycles);
  ASSERT_EQ(csv.rows.size(), s.cycles);
  EXPECT_EQ(csv.header, split(csv_header()));
  const int c_cycle = csv.column("cycle"), c_t = csv.column("t_s");
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    ASSERT_EQ(csv.rows[r].size(), csv.header.size()) << "row " << r;
    ASSERT_EQ(std::stoull(csv.rows[r][static_cast<std::size_t>(c_cycle)]), r) << "row " << r;
    ASSERT_NEAR(csv.value(r, c_t), static_cast<double>(r) * o.plant.period_s, 1e-12) << "row " << r;
  }
  // The last row's measured configuration is the summary's final state.
  const std::size_t last = csv.rows.size() - 1;
  Vector15d q;
  for (int i = 0; i < kNumJoints; ++i) q[i] = csv.value(last, csv.column("q_meas_" + std::to_string(i)));
  control::KinematicsData kin;
  control::forward_kinematics(model, q, kin);
  const char* pos_cols[2] = {"pos_err_l_m", "pos_err_r_m"};
  const char* rot_cols[2] = {"rot_err_l_rad", "rot_err_r_rad"};
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    const double pos = (kin.X_BT[a].p - o.target.X_BT[a].p).norm();
    const double rot = control::rotation_angle_between(kin.X_BT[a].R, o.target.X_BT[a].R);
    EXPECT_NEAR(pos, s.final_error[a].position_error_m, 1e-12);
    EXPECT_NEAR(rot, s.final_error[a].rotation_error_rad, 1e-12);
    EXPECT_NEAR(csv.value(last, csv.column(pos_cols[a])), s.final_error[a].position_error_m, 1e-12);
    EXPECT_NEAR(csv.value(last, csv.column(rot_cols[a])), s.final_error[a].rotation_error_rad, 1e-12);
    EXPECT_LE(s.final_error[a].position_error_m, o.tolerance_position_m);
    EXPECT_LE(s.final_error[a].rotation_error_rad, o.tolerance_rotation_rad);
  }
  // q_cmd integrates the logged increments: q_cmd[k] = q_cmd[k-1] + dq[k] (spot check, exact sums).
  for (int i = 0; i < kNumJoints; ++i) {
    const int c_qc = csv.column("q_cmd_" + std::to_string(i)), c_dq = csv.column("dq_" + std::to_string(i));
    for (std::size_t r = 1; r < csv.rows.size(); r += 97)
      ASSERT_EQ(csv.value(r, c_qc), csv.value(r - 1, c_qc) + csv.value(r, c_dq)) << "joint " << i << " row " << r;
  }
}

// --- guards --------------------------------------------------------------------------------------

// Forwards to a real link and records what was written.
class SpyLink final : public control::RobotLink {
 public:
  explicit SpyLink(control::RobotLink& inner) : inner_(inner) {}
  control::LinkStatus read(control::JointMeasurement& out) noexcept override { return inner_.read(out); }
  control::LinkStatus write(const Vector15d& dq) noexcept override {
    ++writes;
    if (!dq.allFinite()) ++nonfinite_writes;
    if (!dq.isZero(0.0)) ++nonzero_writes;
    return inner_.write(dq);
  }
  int writes = 0, nonfinite_writes = 0, nonzero_writes = 0;

 private:
  control::RobotLink& inner_;
};

TEST(Sim, NaNTargetEndsTheRunWithAControlFault) {
  control::TaskTarget t = default_target(sda10());
  t.X_BT[1].p.y() = kNaN;
  const SimSummary s = run_sim(sda10(), quiet_options(t));
  EXPECT_EQ(s.fault, "control_error");
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.cycles, 1u);
}

TEST(Sim, NaNNeverReachesTheRobot) {
  const auto& model = sda10();
  const Vector15d q0 = model.q_home();
  // NaN target from the first cycle: the command never moves.
  for (int which = 0; which < 3; ++which) {
    hostsim::SimulatedRobot robot(model, hostsim::PlantParams{}, q0);
    SpyLink spy(robot);
    test_support::FreeMotion cycle_fm(model, spy, CycleOptions{});
    ASSERT_TRUE(cycle_fm.initialize());
    ControlCycle& cycle = cycle_fm.cycle;
    control::TaskTarget t = default_target(model);
    if (which == 0) t.X_BT[0].p.x() = kNaN;
    if (which == 1) t.X_BT[1].R(2, 1) = kNaN;
    if (which == 2) t.X_BT[0].p.z() = std::numeric_limits<double>::infinity();
    cycle.set_target(t);
    for (int k = 0; k < 100; ++k) {
      const CycleResult r = cycle.step(CycleClock{}, false);
      ASSERT_EQ(r.fault, CycleFault::kControl) << "cycle " << k;
      if (k == 0) {
        EXPECT_EQ(r.control_status, control::Status::kNonFiniteInput);
      }
      ASSERT_TRUE(robot.q_commanded() == q0) << "cycle " << k;
    }
    EXPECT_EQ(spy.writes, 100);  // the hold keeps the link alive
    EXPECT_EQ(spy.nonfinite_writes, 0);
    EXPECT_EQ(spy.nonzero_writes, 0);
    EXPECT_EQ(robot.rejected_writes(), 0u);
    EXPECT_TRUE(cycle.q_cmd() == q0);
  }
  // NaN target in the middle of a motion: the command freezes where it was.
  hostsim::SimulatedRobot robot(model, hostsim::PlantParams{}, q0);
  SpyLink spy(robot);
  test_support::FreeMotion cycle_fm(model, spy, CycleOptions{});
  ASSERT_TRUE(cycle_fm.initialize());
  ControlCycle& cycle = cycle_fm.cycle;
  cycle.set_target(default_target(model));
  for (int k = 0; k < 200; ++k) ASSERT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kNone);
  ASSERT_GT(spy.nonzero_writes, 0);
  const Vector15d frozen = robot.q_commanded();
  control::TaskTarget bad = default_target(model);
  bad.X_BT[0].p.x() = kNaN;
  cycle.set_target(bad);
  const int nonzero_before = spy.nonzero_writes;
  for (int k = 0; k < 100; ++k) ASSERT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kControl);
  EXPECT_TRUE(robot.q_commanded() == frozen);
  EXPECT_EQ(spy.nonzero_writes, nonzero_before);
  EXPECT_EQ(spy.nonfinite_writes, 0);
  EXPECT_EQ(robot.rejected_writes(), 0u);
}

// A link double: `ok_reads` fresh measurements (the first is taken by initialize()), then
// `after` forever; optionally NaN angles from read `nan_from` on.
class FakeLink final : public control::RobotLink {
 public:
  FakeLink(const Vector15d& q, int ok_reads, control::LinkStatus after) : q_(q), ok_reads_(ok_reads), after_(after) {}
  control::LinkStatus read(control::JointMeasurement& out) noexcept override {
    ++reads;
    if (reads > ok_reads_) return after_;
    out.q_rad = q_;
    if (nan_from > 0 && reads >= nan_from) out.q_rad[3] = kNaN;
    out.sequence = static_cast<std::uint32_t>(reads);
    out.t_ns = reads * 2'000'000;
    return control::LinkStatus::kOk;
  }
  control::LinkStatus write(const Vector15d& dq) noexcept override {
    ++writes;
    if (!dq.allFinite()) ++nonfinite_writes;
    if (!dq.isZero(0.0)) ++nonzero_writes;
    return control::LinkStatus::kOk;
  }
  void reset_counts() { writes = nonfinite_writes = nonzero_writes = 0; }
  int reads = 0, writes = 0, nonfinite_writes = 0, nonzero_writes = 0;
  int nan_from = 0;

 private:
  Vector15d q_;
  int ok_reads_;
  control::LinkStatus after_;
};

TEST(Sim, StaleLinkFaultsAfterExactlyStaleCyclesMaxPlusOne) {
  const auto& model = sda10();
  for (int stale_max : {0, 1, 5, 20}) {
    for (int ok_reads : {1, 2, 10}) {
      FakeLink link(model.q_home(), ok_reads, control::LinkStatus::kNoData);
      CycleOptions opts;
      opts.stale_cycles_max = stale_max;
      test_support::FreeMotion cycle_fm(model, link, opts);
      ASSERT_TRUE(cycle_fm.initialize());
      ControlCycle& cycle = cycle_fm.cycle;
      cycle.set_target(default_target(model));  // keep it moving, so the hold after the fault shows
      const int fresh_cycles = ok_reads - 1;    // initialize() took the first fresh read
      for (int k = 1; k <= fresh_cycles; ++k) {
        const CycleResult r = cycle.step(CycleClock{}, false);
        ASSERT_EQ(r.read_status, control::LinkStatus::kOk);
        ASSERT_EQ(r.fault, CycleFault::kNone);
      }
      for (int n = 1; n <= stale_max; ++n) {
        const CycleResult r = cycle.step(CycleClock{}, false);
        ASSERT_EQ(r.read_status, control::LinkStatus::kNoData);
        ASSERT_EQ(r.fault, CycleFault::kNone) << "stale_max " << stale_max << " after " << n << " stale cycles";
      }
      const CycleResult r = cycle.step(CycleClock{}, false);
      EXPECT_EQ(r.fault, CycleFault::kLinkStale) << "stale_max " << stale_max << " ok_reads " << ok_reads;
      EXPECT_EQ(cycle.cycles(), static_cast<std::uint64_t>(fresh_cycles + stale_max + 1));
      // Latched: the cycle holds (zero increments) from here on.
      link.reset_counts();
      for (int k = 0; k < 10; ++k) EXPECT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kLinkStale);
      EXPECT_EQ(link.writes, 10);
      EXPECT_EQ(link.nonzero_writes, 0);
    }
  }
}

// Fresh for one read, then no data for exactly `gap` reads, then fresh again, repeatedly.
class GappyLink final : public control::RobotLink {
 public:
  GappyLink(const Vector15d& q, int gap) : q_(q), gap_(gap) {}
  control::LinkStatus read(control::JointMeasurement& out) noexcept override {
    const bool fresh = (reads_++ % (gap_ + 1)) == 0;
    if (!fresh) return control::LinkStatus::kNoData;
    out.q_rad = q_;
    return control::LinkStatus::kOk;
  }
  control::LinkStatus write(const Vector15d&) noexcept override { return control::LinkStatus::kOk; }

 private:
  Vector15d q_;
  int gap_;
  int reads_ = 0;
};

TEST(Sim, StaleCounterResetsOnFreshData) {
  const auto& model = sda10();
  CycleOptions opts;  // stale_cycles_max = 20
  GappyLink ok_link(model.q_home(), opts.stale_cycles_max);
  test_support::FreeMotion ok_cycle_fm(model, ok_link, opts);
  ASSERT_TRUE(ok_cycle_fm.initialize());
  ControlCycle& ok_cycle = ok_cycle_fm.cycle;
  for (int k = 0; k < 500; ++k) ASSERT_EQ(ok_cycle.step(CycleClock{}, false).fault, CycleFault::kNone) << k;
  GappyLink bad_link(model.q_home(), opts.stale_cycles_max + 1);
  test_support::FreeMotion bad_cycle_fm(model, bad_link, opts);
  ASSERT_TRUE(bad_cycle_fm.initialize());
  ControlCycle& bad_cycle = bad_cycle_fm.cycle;
  CycleFault f = CycleFault::kNone;
  for (int k = 0; k < 500 && f == CycleFault::kNone; ++k) f = bad_cycle.step(CycleClock{}, false).fault;
  EXPECT_EQ(f, CycleFault::kLinkStale);
  EXPECT_EQ(bad_cycle.cycles(), static_cast<std::uint64_t>(opts.stale_cycles_max + 1));
}

TEST(Sim, LostLinkAndNaNMeasurementFaultAndHold) {
  const auto& model = sda10();
  {
    FakeLink link(model.q_home(), 5, control::LinkStatus::kLost);
    test_support::FreeMotion cycle_fm(model, link, CycleOptions{});
    ASSERT_TRUE(cycle_fm.initialize());
    ControlCycle& cycle = cycle_fm.cycle;
    cycle.set_target(default_target(model));
    for (int k = 1; k <= 4; ++k) ASSERT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kNone);
    EXPECT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kLinkLost);
    link.reset_counts();
    for (int k = 0; k < 5; ++k) (void)cycle.step(CycleClock{}, false);
    EXPECT_EQ(link.nonzero_writes, 0);
  }
  {
    FakeLink link(model.q_home(), 1000, control::LinkStatus::kOk);
    link.nan_from = 4;
    test_support::FreeMotion cycle_fm(model, link, CycleOptions{});
    ASSERT_TRUE(cycle_fm.initialize());
    ControlCycle& cycle = cycle_fm.cycle;
    cycle.set_target(default_target(model));
    for (int k = 1; k <= 2; ++k) ASSERT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kNone);
    ASSERT_GT(link.nonzero_writes, 0);
    link.reset_counts();
    EXPECT_EQ(cycle.step(CycleClock{}, false).fault, CycleFault::kNonFiniteMeasurement);
    for (int k = 0; k < 5; ++k) (void)cycle.step(CycleClock{}, false);
    EXPECT_EQ(link.writes, 6);
    EXPECT_EQ(link.nonfinite_writes, 0);
    EXPECT_EQ(link.nonzero_writes, 0);
    EXPECT_TRUE(cycle.q_cmd().allFinite());
  }
}

}  // namespace
}  // namespace dualarm::firmware
