// The ATI CAN driver (AtiCanFtPort) against the simulated NETCANOEM node (AtiCanSensorServer) over
// the in-process seqpacket CAN pair. Start-up runs with the server serviced on a helper thread
// (start() blocks); afterwards both run on the test thread: port.read() (drain, convert, poll),
// then server.service() (answer the poll), alternately, as one 2 ms cycle each.
#include <dualarm/drivers/ati_can_port.hpp>
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/seqpacket_can_bus.hpp>
#include <dualarm/hostsim/ati_can_server.hpp>

#include <Eigen/SVD>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

namespace dualarm {
namespace {

using control::FtMeasurement;
using control::LinkStatus;
using control::Vector6d;
using drivers::AtiCanFtPort;
using drivers::AtiCanPortOptions;
using hostsim::AtiCanSensorServer;
using hostsim::AtiCanServerParams;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

AtiCanPortOptions fast_options() {
  AtiCanPortOptions o;
  o.startup_timeout = std::chrono::milliseconds(20);
  o.startup_retries = 2;
  return o;
}

struct Rig {
  explicit Rig(const AtiCanServerParams& params = hostsim::make_ati_can_server_params(7),
               const AtiCanPortOptions& options = fast_options(), bool filter = true)
      : pair(drivers::make_seqpacket_can_pair()), server(*pair.device, params), port(*pair.host, options) {
    if (filter) pair.host->set_receive_filter(drivers::ati_can_answer_ids(options.base));
  }

  // start() with the node serviced on a helper thread (joined before returning or rethrowing).
  void start(const Vector6d& w = Vector6d::Zero()) {
    std::atomic<bool> stop{false};
    std::thread node([&] {
      while (!stop.load()) {
        (void)pair.device->wait_readable(std::chrono::milliseconds(1));
        (void)server.service(w);
      }
    });
    try {
      port.start();
    } catch (...) {
      stop = true;
      node.join();
      throw;
    }
    stop = true;
    node.join();
  }

  // One cycle: the driver reads (and polls), then the node answers with wrench w.
  LinkStatus cycle(const Vector6d& w, FtMeasurement& m) {
    const LinkStatus s = port.read(m);
    (void)server.service(w);
    return s;
  }

  // Runs n cycles; returns the status of the last.
  LinkStatus run(int n, const Vector6d& w, FtMeasurement& m) {
    LinkStatus s = LinkStatus::kError;
    for (int i = 0; i < n; ++i) s = cycle(w, m);
    return s;
  }

  drivers::SeqpacketCanPair pair;
  AtiCanSensorServer server;
  AtiCanFtPort port;
};

std::array<double, 6> offsets_of(const AtiCanServerParams& p) {
  std::array<double, 6> b{};
  for (std::size_t i = 0; i < 6; ++i) b[i] = static_cast<double>(p.gauge_offsets[i]);
  return b;
}

// The quantisation bound of the server's file comment: per output row r of [F; T],
// ½ Σ_j |M_rj| / CP_r; returned in the FtMeasurement order [T; F].
Vector6d quantisation_bound_TF(const drivers::AtiCanCalibration& cal) {
  Vector6d b_FT;
  for (int r = 0; r < 6; ++r)
    b_FT[r] = 0.5 * cal.M.row(r).cwiseAbs().sum() / (r < 3 ? cal.counts_per_force : cal.counts_per_torque);
  Vector6d b_TF;
  b_TF << b_FT.tail<3>(), b_FT.head<3>();
  return b_TF;
}

TEST(AtiCanServer, CalibrationIsRealisticAndWellConditioned) {
  const AtiCanServerParams p = hostsim::make_ati_can_server_params(7);
  int off_diagonal = 0;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) off_diagonal += (r != c && p.M(r, c) != 0.0) ? 1 : 0;
  EXPECT_EQ(off_diagonal, 30) << "a seeded perturbation makes every coefficient non-zero";
  EXPECT_FALSE(p.M.isApprox(p.M.transpose(), 1e-3));
  // D-free part well conditioned: scale each row to unit max-norm.
  Matrix6d N = p.M;
  for (int r = 0; r < 6; ++r) N.row(r) /= N.row(r).cwiseAbs().maxCoeff();
  const Eigen::JacobiSVD<Matrix6d> svd(N);
  EXPECT_LT(svd.singularValues()[0] / svd.singularValues()[5], 5.0);
  const Eigen::JacobiSVD<Matrix6d> svd_M(p.M);
  const double cond_M = svd_M.singularValues()[0] / svd_M.singularValues()[5];
  EXPECT_LT(cond_M, 5.0) << "the row scales (counts per unit x range) are within a factor 2";
  // Every single-axis full-scale load (±290 N, ±580 N, ±10 N m) stays inside the gauge range and
  // uses a good part of it; the offsets are within ±1500.
  AtiCanServerParams q = p;
  q.gauge_offsets = {};
  auto pair = drivers::make_seqpacket_can_pair();
  const AtiCanSensorServer server(*pair.device, q);
  const double full_scale_TF[6] = {10, 10, 10, 290, 290, 580};
  for (int axis = 0; axis < 6; ++axis) {
    Vector6d w = Vector6d::Zero();
    w[axis] = full_scale_TF[axis];
    const auto g = server.gauges_for(w);
    int largest = 0;
    for (const std::int16_t v : g) largest = std::max(largest, std::abs(static_cast<int>(v)));
    EXPECT_LT(largest, 32767) << "axis " << axis;
    EXPECT_GT(largest, 10000) << "axis " << axis;
  }
  for (const std::int16_t o : p.gauge_offsets) EXPECT_LE(std::abs(static_cast<int>(o)), 1500);
  EXPECT_FALSE((hostsim::make_ati_can_server_params(8).M.isApprox(p.M))) << "the seed matters";
}

TEST(AtiCanPort, StartupReadsIdentityAndCalibrationOfTheNode) {
  Rig rig;
  EXPECT_FALSE(rig.port.started());
  FtMeasurement m;
  EXPECT_EQ(rig.port.read(m), LinkStatus::kError) << "read() before start()";
  EXPECT_EQ(rig.pair.host->counters().tx_frames, 0u) << "nothing is sent before start()";
  rig.start();
  ASSERT_TRUE(rig.port.started());
  EXPECT_EQ(rig.port.identity().serial_string(), "FT24042");
  EXPECT_EQ(rig.port.identity().firmware.major, 2);
  EXPECT_EQ(rig.port.identity().firmware.minor, 5);
  EXPECT_EQ(rig.port.identity().firmware.build, 300);
  const drivers::AtiCanCalibration expected = rig.server.calibration();
  EXPECT_EQ(rig.port.calibration().counts_per_force, expected.counts_per_force);
  EXPECT_EQ(rig.port.calibration().counts_per_torque, expected.counts_per_torque);
  EXPECT_EQ(rig.port.calibration().M, expected.M) << "bit-exact: the matrix crosses as float";
  // The start-up sequence: serial, firmware, counts and six rows; nothing else.
  EXPECT_EQ(rig.server.counters().requests, 9u);
}

TEST(AtiCanPort, StartupNamesWhatWasNotAnswered) {
  {
    Rig rig;
    rig.server.faults().silent = true;
    try {
      rig.start();
      FAIL() << "start() must throw";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("read serial number"), std::string::npos) << msg;
      EXPECT_NE(msg.find("0x20"), std::string::npos) << msg;
      EXPECT_NE(msg.find("seqpacket"), std::string::npos) << msg;
      EXPECT_NE(msg.find("2 tries"), std::string::npos) << msg;
    }
    EXPECT_FALSE(rig.port.started());
    EXPECT_EQ(rig.server.counters().requests, 2u) << "one request per try";
  }
  {
    Rig rig;
    rig.server.faults().unanswered_opcodes = 1U << 7;
    try {
      rig.start();
      FAIL() << "start() must throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("counts per unit"), std::string::npos) << e.what();
    }
  }
  {
    Rig rig;
    rig.server.faults().unanswered_opcodes = 1U << 2;
    try {
      rig.start();
      FAIL() << "start() must throw";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("matrix row 0 (Fx)"), std::string::npos) << msg;
      EXPECT_NE(msg.find("0x202, 0x203, 0x204"), std::string::npos) << msg;
    }
  }
  {
    AtiCanServerParams p = hostsim::make_ati_can_server_params(7);
    p.M.row(5) = p.M.row(4);  // singular: the node cannot invert it
    auto pair = drivers::make_seqpacket_can_pair();
    EXPECT_THROW((AtiCanSensorServer(*pair.device, p)), std::invalid_argument);
  }
}

TEST(AtiCanPort, StartupRejectsIllConditionedCalibration) {
  AtiCanServerParams p = hostsim::make_ati_can_server_params(7);
  p.M.row(5) = p.M.row(4);
  p.M(5, 0) += 2e-7;  // invertible (and still so in float) but nearly singular
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) p.M(r, c) = static_cast<double>(static_cast<float>(p.M(r, c)));
  const Eigen::JacobiSVD<Matrix6d> svd(p.M);
  ASSERT_GT(svd.singularValues()[0] / svd.singularValues()[5], 1e6);
  AtiCanPortOptions o = fast_options();
  Rig rig(p, o);
  try {
    rig.start();
    FAIL() << "start() must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ill-conditioned"), std::string::npos) << e.what();
  }
}

TEST(AtiCanPort, WrenchesRoundTripWithinQuantisation) {
  Rig rig;
  rig.start();
  rig.port.set_bias_gauges(offsets_of(rig.server.params()));
  const Vector6d bound = quantisation_bound_TF(rig.port.calibration());
  // The bound is small (Mini45 resolution order) but not zero.
  EXPECT_LT(bound.tail<3>().maxCoeff(), 0.1);
  EXPECT_LT(bound.head<3>().maxCoeff(), 0.005);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FtMeasurement m;
  ASSERT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kNoData) << "first cycle only polls";
  double worst_ratio = 0.0;
  std::uint32_t last_seq = 0;
  Vector6d answered = Vector6d::Zero();  // the wrench the pending poll was answered with
  for (int i = 0; i < 500; ++i) {
    const std::int64_t t0 = drivers::can_monotonic_ns();
    ASSERT_EQ(rig.port.read(m), LinkStatus::kOk) << i;
    const std::int64_t t1 = drivers::can_monotonic_ns();
    EXPECT_FALSE(m.saturated);
    EXPECT_EQ(m.sequence, last_seq + 1);
    last_seq = m.sequence;
    EXPECT_GE(m.t_ns, t0);
    EXPECT_LE(m.t_ns, t1);
    for (int k = 0; k < 6; ++k) {
      const double err = std::abs(m.wrench_S[k] - answered[k]);
      EXPECT_LE(err, bound[k] + 1e-9) << "axis " << k << " sample " << i;
      worst_ratio = std::max(worst_ratio, err / bound[k]);
    }
    // [T; F] within about a third of the single-axis ranges; answers the poll read() just sent.
    answered << 3 * u(rng), 3 * u(rng), 3 * u(rng), 90 * u(rng), 90 * u(rng), 180 * u(rng);
    (void)rig.server.service(answered);
  }
  EXPECT_GT(worst_ratio, 0.2) << "the quantisation is really exercised";
  EXPECT_EQ(rig.port.counters().lost, 0u);
  EXPECT_EQ(rig.port.counters().malformed, 0u);
  EXPECT_EQ(rig.port.counters().received, 500u);
}

TEST(AtiCanPort, SequenceAndOnePollPerCycle) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kNoData);
  for (std::uint32_t k = 1; k <= 100; ++k) {
    ASSERT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
    EXPECT_EQ(m.sequence, k);
  }
  EXPECT_EQ(rig.port.can_counters().polls_sent, 101u);
  EXPECT_EQ(rig.server.counters().sg_answers, 101u);
  EXPECT_EQ(rig.port.counters().received, 100u);
  EXPECT_EQ(rig.port.can_counters().answered, 100u);
  EXPECT_EQ(rig.port.counters().lost, 0u);
  EXPECT_EQ(rig.port.counters().stale_cycles, 0u);
}

TEST(AtiCanPort, HostSideBias) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  (void)rig.run(3, Vector6d::Zero(), m);
  // Unbiased, the offsets show: M · offsets ./ CP.
  const auto& cal = rig.port.calibration();
  Vector6d sg;
  for (int i = 0; i < 6; ++i) sg[i] = rig.server.params().gauge_offsets[static_cast<std::size_t>(i)];
  const Vector6d ft = cal.M * sg;
  EXPECT_NEAR(m.wrench_S[5], ft[2] / cal.counts_per_force, 1e-9);
  EXPECT_GT(m.wrench_S.tail<3>().norm(), 1.0) << "the offsets are a visible bias";

  rig.port.request_bias(20);
  EXPECT_TRUE(rig.port.bias_pending());
  (void)rig.run(19, Vector6d::Zero(), m);
  EXPECT_TRUE(rig.port.bias_pending()) << "19 samples so far";
  (void)rig.run(1, Vector6d::Zero(), m);
  EXPECT_FALSE(rig.port.bias_pending());
  EXPECT_EQ(rig.port.bias_gauges(), offsets_of(rig.server.params()));

  Vector6d w;
  w << 0.5, -0.25, 0.1, 20.0, -35.0, 60.0;
  (void)rig.run(2, w, m);  // the poll of the first cycle is answered with w
  const Vector6d bound = quantisation_bound_TF(cal);
  for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(m.wrench_S[k] - w[k]), bound[k] + 1e-9) << k;
}

TEST(AtiCanPort, SaturatedGaugesAreFlagged) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  EXPECT_FALSE(m.saturated);
  rig.server.faults().saturate_gauge = 3;
  (void)rig.run(2, Vector6d::Zero(), m);
  EXPECT_TRUE(m.saturated);
  EXPECT_EQ(rig.port.latest_sample().saturated_mask, 1U << 3);
  rig.server.faults().saturate_gauge = -1;
  // A load far beyond the range saturates on its own (Fz 3000 N).
  Vector6d w = Vector6d::Zero();
  w[5] = 3000.0;
  (void)rig.run(2, w, m);
  EXPECT_TRUE(m.saturated);
  EXPECT_NE(rig.port.latest_sample().saturated_mask, 0);
  (void)rig.run(2, Vector6d::Zero(), m);
  EXPECT_FALSE(m.saturated);
  EXPECT_EQ(rig.port.can_counters().saturated_samples, 4u);
}

TEST(AtiCanPort, StaleWithinConfiguredCyclesAfterTheNodeStops) {
  AtiCanPortOptions o = fast_options();
  o.stale_cycles = 5;
  Rig rig(hostsim::make_ati_can_server_params(7), o);
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(10, Vector6d::Zero(), m), LinkStatus::kOk);
  const std::uint32_t seq = m.sequence;
  rig.server.faults().silent = true;
  // The last answered poll is delivered in the next cycle; then 4 kNoData, then kLost.
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kNoData) << i;
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kLost);
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kLost);
  EXPECT_EQ(m.sequence, seq + 1) << "no sample while stale";
  EXPECT_EQ(rig.port.counters().stale_cycles, 2u);
  EXPECT_EQ(rig.port.counters().lost, 6u) << "one per unanswered poll";
  rig.server.faults().silent = false;
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kLost) << "the poll of this cycle is answered next";
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
  EXPECT_EQ(m.sequence, seq + 2);
  // Every poll but the one just sent is answered in time or lost.
  EXPECT_EQ(rig.port.can_counters().answered + rig.port.counters().lost, rig.port.can_counters().polls_sent - 1);
}

TEST(AtiCanPort, LostSecondFrameGivesNoBogusSample) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  const FtMeasurement before = m;
  rig.server.faults().drop_second_frame = true;
  Vector6d w = Vector6d::Zero();
  w[5] = 100.0;  // would change the reading if a half sample were used
  LinkStatus s = LinkStatus::kOk;
  s = rig.cycle(w, m);  // delivers the last complete answer (zero load)
  EXPECT_EQ(s, LinkStatus::kOk);
  const std::uint32_t seq = m.sequence;
  for (int i = 0; i < 8; ++i) s = rig.cycle(w, m);
  EXPECT_EQ(s, LinkStatus::kLost);
  EXPECT_EQ(m.sequence, seq);
  EXPECT_EQ(m.wrench_S, before.wrench_S) << "out untouched";
  EXPECT_EQ(rig.port.can_counters().incomplete, 7u) << "each new first half replaces a pending one";
  EXPECT_EQ(rig.port.counters().lost, 8u);
  EXPECT_EQ(rig.port.counters().received, 3u);
}

TEST(AtiCanPort, OrphanSecondFramesAndWrongDlcAreCounted) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  const std::uint64_t received = rig.port.counters().received;
  rig.server.faults().drop_first_frame = true;
  (void)rig.run(4, Vector6d::Zero(), m);  // 1 delivered (answered before the fault), 3 orphans
  EXPECT_EQ(rig.port.counters().out_of_order, 3u);
  EXPECT_EQ(rig.port.counters().received, received + 1);
  rig.server.faults().drop_first_frame = false;
  rig.server.faults().wrong_dlc = true;
  (void)rig.run(3, Vector6d::Zero(), m);  // 1 orphan (from before), then 2 bad answers
  rig.server.faults().wrong_dlc = false;
  EXPECT_EQ(rig.run(2, Vector6d::Zero(), m), LinkStatus::kOk);  // 1 more bad answer, then good
  // A first frame with dlc 7 is malformed; its second half then has no first half: an orphan.
  EXPECT_EQ(rig.port.counters().malformed, 3u);
  EXPECT_EQ(rig.port.counters().out_of_order, 3u + 1u + 3u);
  EXPECT_EQ(rig.port.counters().received, received + 2);
}

TEST(AtiCanPort, StatusErrorSamplesAreNotDelivered) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  EXPECT_FALSE(rig.port.latest_status().any_error);
  rig.server.faults().extra_status_bits = drivers::kAtiCanAnyError | drivers::kAtiCanSupplyTooLow;
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);  // the answer from before the fault
  const std::uint32_t seq = m.sequence;
  LinkStatus s = LinkStatus::kOk;
  for (int i = 0; i < 6; ++i) s = rig.cycle(Vector6d::Zero(), m);
  EXPECT_EQ(s, LinkStatus::kLost);
  EXPECT_EQ(m.sequence, seq);
  EXPECT_TRUE(rig.port.latest_status().any_error);
  EXPECT_TRUE(rig.port.latest_status().supply_out_of_range);
  EXPECT_FALSE(rig.port.latest_status().temperature_out_of_range);
  EXPECT_EQ(rig.port.can_counters().status_errors, 6u);
  EXPECT_EQ(rig.port.counters().lost, 0u) << "the polls were answered";
  // A warning bit without bit 15 is reported but the data is used.
  rig.server.faults().extra_status_bits = drivers::kAtiCanWatchdogReset;
  (void)rig.run(2, Vector6d::Zero(), m);
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
  EXPECT_TRUE(rig.port.latest_status().watchdog_reset);
  EXPECT_FALSE(rig.port.latest_status().any_error);
}

can_frame error_frame(std::uint32_t error_class, std::uint8_t controller = 0) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | error_class;
  f.len = CAN_ERR_DLC;
  f.data[1] = controller;
  return f;
}

TEST(AtiCanPort, BusOffIsCountedAndReportedUntilRestart) {
  Rig rig;
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  rig.server.faults().silent = true;  // a controller in bus-off receives nothing
  ASSERT_EQ(rig.pair.device->inject(error_frame(CAN_ERR_BUSOFF)), drivers::CanIoStatus::kOk);
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kError);
  EXPECT_TRUE(rig.port.bus_off());
  EXPECT_TRUE(rig.port.last_error().bus_off);
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kError) << "latched";
  EXPECT_EQ(rig.port.can_counters().bus_off_events, 1u);
  EXPECT_EQ(rig.pair.host->counters().bus_off_events, 1u);
  EXPECT_EQ(rig.pair.host->counters().error_frames, 1u);
  // The controller restarts; the node answers again.
  ASSERT_EQ(rig.pair.device->inject(error_frame(CAN_ERR_RESTARTED)), drivers::CanIoStatus::kOk);
  rig.server.faults().silent = false;
  EXPECT_NE(rig.cycle(Vector6d::Zero(), m), LinkStatus::kError);
  EXPECT_FALSE(rig.port.bus_off());
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
  // A controller warning is counted, not fatal.
  ASSERT_EQ(rig.pair.device->inject(error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING)), drivers::CanIoStatus::kOk);
  EXPECT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
  EXPECT_EQ(rig.port.can_counters().controller_warnings, 1u);
  EXPECT_EQ(rig.port.can_counters().error_frames, 3u);
}

TEST(AtiCanPort, ForeignFramesAreFilteredOrIgnored) {
  // Another node's SG answers (base 0x21, a different load), an extended and a remote frame with
  // this node's first-answer id: the exact-id filter drops them; the samples are this node's.
  auto inject_foreign = [](Rig& rig) {
    can_frame a{};
    a.can_id = 0x210;
    a.len = 8;
    a.data[2] = 0x7F;  // would be a huge gauge 0
    can_frame b{};
    b.can_id = 0x211;
    b.len = 6;
    can_frame eff{};
    eff.can_id = CAN_EFF_FLAG | 0x200;
    eff.len = 8;
    can_frame rtr{};
    rtr.can_id = CAN_RTR_FLAG | 0x201;
    rtr.len = 6;
    for (const can_frame& f : {a, b, eff, rtr}) ASSERT_EQ(rig.pair.device->inject(f), drivers::CanIoStatus::kOk);
  };
  for (const bool filter : {true, false}) {
    SCOPED_TRACE(filter ? "filter" : "no filter");
    Rig rig(hostsim::make_ati_can_server_params(7), fast_options(), filter);
    rig.start();
    rig.port.set_bias_gauges(offsets_of(rig.server.params()));
    FtMeasurement m;
    ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
    for (int i = 0; i < 5; ++i) {
      inject_foreign(rig);
      ASSERT_EQ(rig.cycle(Vector6d::Zero(), m), LinkStatus::kOk);
      EXPECT_LT(m.wrench_S.norm(), 0.1);
    }
    EXPECT_EQ(rig.port.counters().out_of_order, 0u);
    EXPECT_EQ(rig.port.counters().malformed, 0u);
    if (filter) {
      EXPECT_EQ(rig.pair.host->counters().filtered, 20u);
      EXPECT_EQ(rig.port.counters().foreign, 0u);
    } else {
      EXPECT_EQ(rig.pair.host->counters().filtered, 0u);
      EXPECT_EQ(rig.pair.host->counters().dropped, 10u) << "extended and remote frames";
      EXPECT_EQ(rig.port.counters().foreign, 10u) << "the other node's answers";
    }
  }
}

TEST(AtiCanPort, DrainIsBounded) {
  AtiCanPortOptions o = fast_options();
  o.max_frames_per_cycle = 4;
  Rig rig(hostsim::make_ati_can_server_params(7), o);
  rig.start();
  FtMeasurement m;
  ASSERT_EQ(rig.run(3, Vector6d::Zero(), m), LinkStatus::kOk);
  for (int i = 0; i < 10; ++i) ASSERT_EQ(rig.pair.device->inject(error_frame(CAN_ERR_PROT)), drivers::CanIoStatus::kOk);
  // Queued: the two answer frames, then 10 error frames; each read() takes at most 4.
  const std::uint64_t rx0 = rig.pair.host->counters().rx_frames;
  (void)rig.cycle(Vector6d::Zero(), m);
  EXPECT_EQ(rig.pair.host->counters().rx_frames - rx0, 2u);
  EXPECT_EQ(rig.pair.host->counters().error_frames, 2u) << "at most 4 frames per read()";
  (void)rig.cycle(Vector6d::Zero(), m);
  EXPECT_EQ(rig.pair.host->counters().rx_frames - rx0, 2u) << "the error frames queued first";
  EXPECT_EQ(rig.pair.host->counters().error_frames, 6u);
}

}  // namespace
}  // namespace dualarm
