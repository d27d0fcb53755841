// `dualarm sim --wire`: the executive against the simulator only through the real protocols (HSC
// and RDT on loopback, the simulator on its own thread and clock). Results agree with lockstep
// within what packet timing explains; injected wire faults are detected and handled.
//
// The link timeout here is 500 ms, not the robot's 40 ms: this host is not real-time and, under
// load (CI runs two test processes on two cores), wakes either thread up to ~100 ms late
// (docs/protocols.md, "Wire-level simulation"). The 40 ms rule itself is tested deterministically
// in test_wire_servers.cpp and tests/drivers/test_udp_links.cpp.
#include <dualarm/sim/grasp_sim.hpp>
#include <dualarm/sim/reach_sim.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::sim;
namespace {

const control::DualArmModel& model() {
  static const control::DualArmModel m(control::sda10_params());
  return m;
}

constexpr std::uint32_t kTolerantLossCycles = 250;  // 500 ms

GraspSimSummary grasp(bool wire, const std::vector<std::string>& faults = {}, const std::string& ft_transport = "rdt",
                      std::uint32_t loss_cycles = kTolerantLossCycles, double ft_stale_s = 0.01) {
  GraspSimOptions o;
  o.scenario = "grasp";
  o.object = config::built_in_object("cardboard_box");
  o.cycle.squeeze.gain_m_s_n = 8e-4;
  for (const auto& f : faults) o.faults.push_back(parse_fault(f));
  o.wire = wire;
  o.wire_options.loss_cycles = loss_cycles;
  o.wire_options.ft_transport = ft_transport;
  o.cycle.monitor.ft_stale_s = ft_stale_s;
  return run_grasp_sim(model(), o);
}

// Sensor 0 stopped: it is stale from the onset to the end of the run (the run goes on 0.2 s after
// the fault, ~100 cycles). Sensor 1 kept streaming: it too may miss a few cycles when this
// non-real-time host stalls the simulator's thread (CI runs two test processes on two cores; one
// CI run saw 6 stale cycles), but far fewer, and it delivered samples to the end.
void expect_only_the_stopped_sensor_went_stale(const WireSummary& w) {
  EXPECT_GT(w.ft[0].stale_cycles, 50u);
  EXPECT_LT(w.ft[1].stale_cycles, w.ft[0].stale_cycles / 2);
  EXPECT_GT(w.ft[1].received, w.ft[0].received + 50u);
}

const GraspSimSummary& lockstep_grasp() {
  static const GraspSimSummary s = grasp(false);
  return s;
}

TEST(WireSim, ReachConvergesLikeLockstep) {
  SimOptions o;
  o.target = default_target(model());
  o.max_duration_s = 8.0;
  const SimSummary lock = run_sim(model(), o);
  o.wire = true;
  o.wire_options.loss_cycles = kTolerantLossCycles;
  const SimSummary wire = run_sim(model(), o);
  ASSERT_TRUE(lock.converged);
  ASSERT_TRUE(wire.converged) << wire.fault;
  EXPECT_TRUE(wire.wire);
  // Same plant, same law: only packet timing differs (a period of phase, the odd late cycle).
  EXPECT_NEAR(wire.time_to_converge_s, lock.time_to_converge_s, 0.3);
  for (std::size_t a = 0; a < 2; ++a) EXPECT_LT(wire.final_error[a].position_error_m, 1e-3);
  const WireSummary& w = wire.wire_summary;
  EXPECT_GT(w.link.sent, 1000u);
  EXPECT_GT(w.bridge.applied, w.link.sent * 9 / 10);  // nearly every increment reached the robot
  EXPECT_EQ(w.link.foreign + w.link.malformed + w.bridge.foreign + w.bridge.malformed, 0u);
  EXPECT_GT(w.round_trip.count, 100u);
}

TEST(WireSim, GraspAgreesWithLockstep) {
  const GraspSimSummary& lock = lockstep_grasp();
  const GraspSimSummary wire = grasp(true);
  ASSERT_EQ(lock.status, "ok");
  ASSERT_EQ(wire.status, "ok") << (wire.faults.empty() ? wire.cycle_fault : wire.faults.front().code);
  EXPECT_TRUE(wire.wire);
  EXPECT_NEAR(wire.t_grasp_s, lock.t_grasp_s, 0.1);
  EXPECT_NEAR(wire.squeeze_error_rms_n, lock.squeeze_error_rms_n, 0.2);
  EXPECT_NEAR(wire.weight_estimate_n, lock.weight_estimate_n, 0.05 * lock.weight_true_n);
  EXPECT_LT(wire.pose_error_final_m, 2e-3);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_GT(wire.wire_summary.ft[a].received, 5000u);
    EXPECT_EQ(wire.wire_summary.ft[a].malformed + wire.wire_summary.ft[a].foreign, 0u);
  }
}

TEST(WireSim, CorruptDuplicatedReorderedAndSpoofedDatagramsAreDroppedAndTheGraspHolds) {
  // All four at once drop about 15 % of the records: five in a row (10 ms, the monitor's F/T age
  // bound, which then rightly faults) happen in about one run in five. This test is about the
  // drops being counted and the grasp holding, so the age bound is 50 ms here.
  const GraspSimSummary s = grasp(true, {"wire-corrupt@7", "wire-duplicate@7", "wire-reorder@7", "wire-spoof@7"}, "rdt",
                                  kTolerantLossCycles, 0.05);
  EXPECT_EQ(s.status, "ok") << (s.faults.empty() ? s.cycle_fault : s.faults.front().code);
  const WireSummary& w = s.wire_summary;
  EXPECT_GT(w.pipe_hsc.corrupted, 50u);
  EXPECT_GT(w.link.malformed, 50u);  // caught by the CRC and header checks
  EXPECT_GT(w.link.duplicates, 50u);
  EXPECT_GT(w.link.old, 100u);       // reordered: late ones dropped
  EXPECT_GT(w.link.foreign, 1000u);  // spoofed: wrong source port
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_GT(w.ft[a].malformed, 50u);  // truncated records
    EXPECT_GT(w.ft[a].out_of_order, 100u);
    EXPECT_GT(w.ft[a].foreign, 1000u);
  }
  EXPECT_NEAR(s.squeeze_error_rms_n, lockstep_grasp().squeeze_error_rms_n, 0.3);
}

TEST(WireSim, ARobotThatStopsAnsweringIsDeclaredLostAfterTheTimeoutAndTheCycleHolds) {
  SimOptions o;
  o.target = default_target(model());
  o.max_duration_s = 5.0;
  o.wire = true;
  o.wire_options.loss_cycles = 100;  // 200 ms
  o.wire_options.faults.push_back(parse_fault("hsc-stop@2"));
  const SimSummary s = run_sim(model(), o);
  EXPECT_EQ(s.fault, "link_lost");
  EXPECT_FALSE(s.converged);
  // Declared about the timeout after the stop and not long after it. The stop is at 2 s on the
  // simulator's clock, which leads the cycle's by the start offset plus any lag of the cycle thread
  // (on a loaded 2-core host: measured 24-58 ms), so the lower bound allows 0.1 s; that the loss
  // came no earlier than the timeout is the missed-cycle count below (the 200 ms in cycles).
  EXPECT_GE(s.simulated_time_s, 2.0 + 0.2 - 0.1);
  EXPECT_LE(s.simulated_time_s, 2.0 + 0.2 + 0.3);
  // Every cycle of the silence counts as missed except the one that declares the loss (it returns
  // kLost, drivers/src/hsc_link.cpp): at least loss_cycles - 1. (It was asserted >= 100 and held
  // only when a cycle before the stop happened to miss too; CI's host once gave exactly 99.)
  EXPECT_GE(s.wire_summary.link.missed_cycles, 99u);
}

TEST(WireSim, AStoppedSensorStreamIsDetectedByTheGraspMonitor) {
  const GraspSimSummary s = grasp(true, {"rdt-stop@8"});
  EXPECT_EQ(s.status, "fault");
  ASSERT_FALSE(s.faults.empty());
  EXPECT_EQ(s.faults.front().code, "ft_stale");
  // The monitor's 10 ms age bound, less up to a period: the last sample may predate the onset.
  EXPECT_GE(s.faults.front().detected_after_ms, 8.0);
  EXPECT_LE(s.faults.front().detected_after_ms, 250.0);  // plus the host's scheduling (see above)
  expect_only_the_stopped_sensor_went_stale(s.wire_summary);
}

TEST(WireSim, SensorsOnCanGraspLikeLockstepAndASilentSensorIsDetected) {
  const GraspSimSummary s = grasp(true, {"can-stop@8"}, "can");
  ASSERT_FALSE(s.faults.empty());
  EXPECT_EQ(s.faults.front().code, "ft_stale");
  EXPECT_GE(s.faults.front().detected_after_ms, 8.0);  // as above
  EXPECT_LE(s.faults.front().detected_after_ms, 250.0);
  // Up to the fault the grasp ran as in lockstep: grasped, lifted, weight estimated.
  EXPECT_TRUE(s.grasped);
  EXPECT_NEAR(s.t_grasp_s, lockstep_grasp().t_grasp_s, 0.1);
  EXPECT_EQ(s.wire_summary.ft_transport, "can");
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_GT(s.wire_summary.can[a].polls_sent, 3000u);
    EXPECT_GT(s.wire_summary.can[a].answered, 3000u);
    EXPECT_EQ(s.wire_summary.ft[a].malformed, 0u);
  }
  expect_only_the_stopped_sensor_went_stale(s.wire_summary);
}

TEST(WireSim, WireFaultsNeedWire) {
  EXPECT_THROW((void)grasp(false, {"wire-loss@1"}), std::invalid_argument);
  EXPECT_THROW((void)parse_fault("wire-bogus@1"), std::invalid_argument);
  EXPECT_TRUE(is_wire_fault("hsc-stop"));
  EXPECT_FALSE(is_wire_fault("slip"));
}

}  // namespace
}  // namespace dualarm::firmware
