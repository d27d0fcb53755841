// Closed-loop grasp scenarios through the real cycle against the simulated robot, object and F/T
// sensors (lockstep): every Table I object is grasped and lifted; the Fig. 19 set-point sequence
// keeps the squeeze regulated; injected faults are detected within their bounds; runs repeat.
#include <dualarm/sim/grasp_sim.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace dualarm::firmware {
using namespace dualarm::sim;
namespace {

GraspSimSummary run(const std::string& scenario, const std::string& object, const std::vector<std::string>& faults = {},
                    const std::string& log = "", bool compensation = true) {
  const control::DualArmModel model(control::sda10_params());
  GraspSimOptions o;
  o.scenario = scenario;
  o.object = config::built_in_object(object);
  if (scenario == "tilt") o.object = config::with_plate(o.object);
  if (scenario == "sinusoid") o.object = config::with_loose_ball(o.object);
  o.compensation = compensation;
  o.cycle.squeeze.gain_m_s_n = 8e-4;
  if (scenario == "tilt" || scenario == "sinusoid") o.cycle.squeeze.setpoint_n = 40.0;  // as dualarm sim
  for (const auto& f : faults) o.faults.push_back(parse_fault(f));
  o.log_path = log;
  return run_grasp_sim(model, o);
}

class EveryObject : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryObject, GraspsLiftsAndEstimatesTheWeight) {
  const GraspSimSummary s = run("grasp", GetParam());
  EXPECT_EQ(s.status, "ok");
  EXPECT_TRUE(s.grasped && s.lifted && s.completed);
  EXPECT_TRUE(s.faults.empty()) << s.faults.front().code;
  EXPECT_LT(s.squeeze_error_rms_n, 1.0);   // steady state < 1 N
  EXPECT_LT(s.squeeze_error_max_n, 10.0);  // transients < 10 N
  EXPECT_LT(s.pose_error_final_m, 2e-3);
  EXPECT_LT(s.slip_m, 1e-3);
  EXPECT_NEAR(s.weight_estimate_n, s.weight_true_n, 0.02 * s.weight_true_n);
}

INSTANTIATE_TEST_SUITE_P(TableI, EveryObject,
                         ::testing::Values("cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"));

class SetpointObjects : public ::testing::TestWithParam<std::string> {};

// Fig. 19's sequence (36 deg up, -72 deg with a leftward shift, a turn about the vertical and
// down to the right), every Table I object. The squeeze stays regulated through the turns because
// the grasp maps the object's motion through the commanded configuration (rigid_object_task_rhs):
// mapped through the measured one, the rigid Cooler's squeeze swung by 12 N (20 N set-point) and
// it slipped out in the -72 deg turn. Measured (docs/grasping.md): rms <= 0.28 N, max <= 1.01 N.
TEST_P(SetpointObjects, FollowTheSequenceWithTheSqueezeRegulated) {
  const GraspSimSummary s = run("setpoints", GetParam());
  EXPECT_EQ(s.status, "ok");
  EXPECT_TRUE(s.completed);
  EXPECT_TRUE(s.faults.empty());
  EXPECT_LT(s.squeeze_error_rms_n, 1.0);  // the steady-state aim
  EXPECT_LT(s.squeeze_error_max_n, 3.0);  // its transient aim is 10 N
  // The true object against its target (Release: at most 0.34 mm, 1e-4 rad). With eq. 11's coupled
  // joint-limit repulsion instead of the null-space one, the held object was pushed off its target
  // (the bucket 7.2 mm, 0.013 rad; under -O1 ASan more).
  EXPECT_LT(s.pose_error_final_m, 3e-3);
  EXPECT_LT(s.pose_error_final_rad, 0.01);
  EXPECT_LT(s.slip_m, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(TableI, SetpointObjects,
                         ::testing::Values("cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"));

// Fig. 21: the Plastic Tub with the 2.3 kg plate tilted 60 degrees, so the bottom pad carries most of
// the weight. Compensated, the squeeze stays regulated: ok. Uncompensated, the bottom pad is pushed
// ever further over its set-point as the tilt grows (13 N over, 6.5 s after the lift; the paper's
// run "failed ... due to force overshoot"): the force-regulation monitor ends the run in a fault.
TEST(GraspScenarios, TiltFailsWithoutLoadCompensationAndHoldsWithIt) {
  const GraspSimSummary on = run("tilt", "plastic_tub", {}, "", true);
  const GraspSimSummary off = run("tilt", "plastic_tub", {}, "", false);
  EXPECT_EQ(on.status, "ok");
  EXPECT_TRUE(on.completed);
  EXPECT_TRUE(on.faults.empty());
  EXPECT_LT(on.squeeze_error_rms_n, 3.0);
  EXPECT_LT(on.squeeze_error_max_n, 10.0);
  EXPECT_EQ(off.status, "fault");
  ASSERT_FALSE(off.faults.empty());
  EXPECT_EQ(off.faults.front().code, "force_regulation");
  EXPECT_GT(off.faults.front().t_s, off.t_lift_s);  // during the tilt, not the squeeze
  EXPECT_GT(off.squeeze_error_max_n, 10.0);
}

// Fig. 22: the Plastic Bucket with the loose 0.9 kg ball, tilted back and forth so the ball runs
// from wall to wall. Both runs complete; the compensated one regulates the squeeze better.
TEST(GraspScenarios, SinusoidWithALooseLoadCompletesAndCompensationHelps) {
  const GraspSimSummary on = run("sinusoid", "plastic_bucket", {}, "", true);
  const GraspSimSummary off = run("sinusoid", "plastic_bucket", {}, "", false);
  EXPECT_EQ(on.status, "ok");
  EXPECT_EQ(off.status, "ok");
  EXPECT_LT(on.squeeze_error_rms_n, off.squeeze_error_rms_n);
  EXPECT_GT(on.squeeze_error_max_n, 5.0);  // the impacts are there (Fig. 22's spikes)
}

double latency_ms(const GraspSimSummary& s, const std::string& code) {
  for (const auto& f : s.faults)
    if (f.code == code) return f.detected_after_ms;
  return -1.0;
}

TEST(GraspFaults, CrushIsDetectedWithin4ms) {
  const GraspSimSummary s = run("setpoints", "cardboard_box", {"crush@16"});
  EXPECT_EQ(s.status, "fault");
  const double ms = latency_ms(s, "crush");
  EXPECT_GE(ms, 0.0);
  EXPECT_LE(ms, 4.0 + 1e-9);
}

TEST(GraspFaults, SlipWhileHoldingIsDetectedWithin20ms) {
  // t = 12 s is while the lifted box is held still before the sequence.
  const GraspSimSummary s = run("setpoints", "cardboard_box", {"slip@12"});
  EXPECT_EQ(s.status, "fault");
  EXPECT_GT(s.slip_m, 1e-3);  // it really slipped in the physics
  const double ms = latency_ms(s, "slip");
  EXPECT_GE(ms, 0.0);
  EXPECT_LE(ms, 20.0 + 1e-9);
}

// Friction x0.1 at 9 s: the box was lifted off at ~7.9 s and is rising with the pads; no weight is
// latched yet. The support falls 4.96 -> 3.2 N and the box drops back to the table.
TEST(GraspFaults, SlipDuringLiftBeforeTheLatchIsDetectedWithin20ms) {
  for (const char* fault : {"slip@8.2", "slip@9"}) {
    const GraspSimSummary s = run("grasp", "cardboard_box", {fault});
    EXPECT_EQ(s.status, "fault") << fault;
    EXPECT_GT(s.slip_m, 1e-3) << fault;  // it really slipped in the physics
    const double ms = latency_ms(s, "slip");
    EXPECT_GE(ms, 0.0) << fault;
    EXPECT_LE(ms, 20.0 + 1e-9) << fault;
  }
}

// Friction x0.1 at 16 s with the box tilted 36 deg: wedged by the normal forces it slides slowly,
// with a 0.5-0.6 N deficit in the support.
TEST(GraspFaults, SlipWhileTiltedIsDetectedWithin20ms) {
  const GraspSimSummary s = run("setpoints", "cardboard_box", {"slip@16"});
  EXPECT_EQ(s.status, "fault");
  EXPECT_GT(s.slip_m, 1e-3);
  const double ms = latency_ms(s, "slip");
  EXPECT_GE(ms, 0.0);
  EXPECT_LE(ms, 20.0 + 1e-9);
}

// The heavier Plastic Bucket in each phase of the sequence (before the latch, held, turning, turned).
TEST(GraspFaults, BucketSlipIsDetectedWithin20msInEveryPhase) {
  for (const char* fault : {"slip@9", "slip@12", "slip@16", "slip@22", "slip@30"}) {
    const GraspSimSummary s = run("setpoints", "plastic_bucket", {fault});
    EXPECT_GT(s.slip_m, 1e-3) << fault;
    const double ms = latency_ms(s, "slip");
    EXPECT_GE(ms, 0.0) << fault;
    EXPECT_LE(ms, 20.0 + 1e-9) << fault;
  }
}

TEST(GraspFaults, StaleSensorIsDetectedWithin12ms) {
  const GraspSimSummary s = run("grasp", "cardboard_box", {"ft-stale@10"});
  const double ms = latency_ms(s, "ft_stale");
  EXPECT_GE(ms, 0.0);
  EXPECT_LE(ms, 12.0 + 1e-9);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(GraspSim, LockstepRunsAreByteIdenticalAndLogTheObject) {
  // setpoints runs ~22,000 cycles, well past the 8192-row ring: the log must still be complete.
  const std::string a = ::testing::TempDir() + "grasp_a.csv", b = ::testing::TempDir() + "grasp_b.csv";
  const GraspSimSummary sa = run("setpoints", "plastic_tub", {}, a);
  const GraspSimSummary sb = run("setpoints", "plastic_tub", {}, b);
  EXPECT_GT(sa.cycles, 2 * TelemetryRing::capacity());
  EXPECT_EQ(sa.telemetry_dropped, 0u);
  const std::string ta = slurp(a), tb = slurp(b);
  ASSERT_FALSE(ta.empty());
  EXPECT_EQ(ta, tb);
  EXPECT_EQ(sa.telemetry_written, sa.cycles);
  EXPECT_NE(ta.find("obj_true_qw"), std::string::npos);
  EXPECT_NE(ta.find("squeeze_setpoint_l_n"), std::string::npos);
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST(GraspSim, BadFaultTextIsRejected) {
  EXPECT_THROW((void)parse_fault("slip"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("melt@3"), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("slip@-1"), std::invalid_argument);
  EXPECT_EQ(parse_fault("crush@2.5").t_s, 2.5);
}

}  // namespace
}  // namespace dualarm::firmware

namespace dualarm::firmware {
namespace {

TEST(GraspScenarios, OnlineWeightEstimateConvergesToTheLoad) {
  const control::DualArmModel model(control::sda10_params());
  GraspSimOptions o;
  o.scenario = "tilt";
  o.object = config::with_plate(config::built_in_object("plastic_tub"));
  o.cycle.squeeze.gain_m_s_n = 8e-4;
  o.cycle.squeeze.setpoint_n = 40.0;
  o.cycle.load.mode = control::LoadEstimatorMode::kOnline;
  const GraspSimSummary s = run_grasp_sim(model, o);
  EXPECT_EQ(s.status, "ok");
  EXPECT_NEAR(s.weight_estimate_n, s.weight_true_n, 0.02 * s.weight_true_n);
  EXPECT_LT(s.squeeze_error_rms_n, 3.0);
}

}  // namespace
}  // namespace dualarm::firmware
