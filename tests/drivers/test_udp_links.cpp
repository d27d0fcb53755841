// The UDP drivers against a hand-driven peer on loopback: source filtering, malformed datagrams,
// sequence rules, loss, the NaN guard, and the RDT port's stream accounting.
#include <dualarm/drivers/hsc_link.hpp>
#include <dualarm/drivers/rdt_port.hpp>
#include <dualarm/drivers/udp.hpp>

#include <gtest/gtest.h>

#include <poll.h>

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace dualarm::drivers {
namespace {

using control::LinkStatus;

constexpr UdpEndpoint kAnyLoopback{0x7F000001U, 0};

// Lets loopback delivery complete before the receiver drains (delivery is asynchronous in principle).
void settle(UdpSocket& rx) { (void)rx.wait_readable(20); }

std::array<std::uint8_t, kHscStateSize> state_bytes(std::uint32_t robot_seq, double q0,
                                                    std::uint32_t status = kHscStatusServoOn | kHscStatusHscActive) {
  HscState st;
  st.robot_sequence = robot_seq;
  st.status = status;
  st.q_rad[0] = q0;
  std::array<std::uint8_t, kHscStateSize> b{};
  EXPECT_EQ(encode_state(st, b), HscStatus::kOk);
  return b;
}

TEST(Udp, SendReceiveTruncationAndEndpoints) {
  UdpSocket a(kAnyLoopback), b(kAnyLoopback);
  ASSERT_NE(a.local().port, 0);
  std::array<std::uint8_t, 8> msg{1, 2, 3, 4, 5, 6, 7, 8};
  ASSERT_EQ(a.send_to(msg, b.local()), UdpIo::kOk);
  settle(b);
  std::array<std::uint8_t, 4> small{};
  std::size_t n = 0;
  UdpEndpoint from{};
  std::int64_t t = 0;
  EXPECT_EQ(b.receive(small, n, from, t), UdpIo::kTruncated);  // 8 bytes into 4: detected, consumed
  EXPECT_EQ(from, a.local());
  EXPECT_EQ(b.receive(small, n, from, t), UdpIo::kWouldBlock);
  EXPECT_EQ(parse_udp_endpoint("127.0.0.1:49152", 1, "x"), (UdpEndpoint{0x7F000001U, 49152}));
  EXPECT_EQ(parse_udp_endpoint("10.0.0.7", 49152, "x"), (UdpEndpoint{0x0A000007U, 49152}));
  EXPECT_EQ(to_string(UdpEndpoint{0xC0A80102U, 80}), "192.168.1.2:80");
  EXPECT_THROW((void)parse_udp_endpoint("127.0.0.1:99999", 1, "--hsc"), std::invalid_argument);
  EXPECT_THROW((void)parse_udp_endpoint(":5", 1, "--hsc"), std::invalid_argument);
  try {
    (void)parse_udp_endpoint("1.2.3.4:x", 1, "--hsc");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--hsc '1.2.3.4:x'"), std::string::npos) << e.what();
  }
}

struct HscFixture : ::testing::Test {
  UdpSocket robot{kAnyLoopback};
  UdpSocket impostor{kAnyLoopback};
  HscRobotLink link{HscLinkConfig{kAnyLoopback, robot.local(), {}, 64}};

  void robot_sends(std::span<const std::uint8_t> bytes, UdpSocket& from) {
    ASSERT_EQ(from.send_to(bytes, link.local()), UdpIo::kOk);
  }
  // The command the link sent last (drains the robot socket).
  std::optional<HscCommand> last_command() {
    (void)robot.wait_readable(20);
    std::optional<HscCommand> last;
    std::array<std::uint8_t, 512> buf{};
    for (;;) {
      std::size_t n = 0;
      UdpEndpoint from{};
      std::int64_t t = 0;
      if (robot.receive(buf, n, from, t) != UdpIo::kOk) break;
      HscCommand c;
      if (decode_command(std::span<const std::uint8_t>(buf.data(), n), c) == HscStatus::kOk) last = c;
    }
    return last;
  }
  LinkStatus read_settled(control::JointMeasurement& m) {
    (void)::poll(nullptr, 0, 2);
    return link.read(m);
  }
};

TEST_F(HscFixture, AcceptsOnlyTheRobotAndCountsEveryDrop) {
  control::JointMeasurement m;
  robot_sends(state_bytes(10, 0.5), impostor);  // right bytes, wrong port
  auto bad = state_bytes(11, 0.6);
  bad[100] ^= 0x01;  // checksum breaks
  robot_sends(bad, robot);
  std::array<std::uint8_t, 5> runt{1, 2, 3, 4, 5};
  robot_sends(runt, robot);
  EXPECT_EQ(read_settled(m), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().foreign, 1u);
  EXPECT_EQ(link.counters().malformed, 2u);
  EXPECT_EQ(link.counters().by_code[static_cast<std::size_t>(HscStatus::kBadChecksum)], 1u);
  EXPECT_EQ(link.counters().by_code[static_cast<std::size_t>(HscStatus::kTruncated)], 1u);
  EXPECT_FALSE(link.have_state());

  robot_sends(state_bytes(20, 0.25), robot);
  robot_sends(state_bytes(20, 0.99), robot);  // duplicate
  robot_sends(state_bytes(19, 0.98), robot);  // old
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  EXPECT_DOUBLE_EQ(m.q_rad[0], 0.25);
  EXPECT_EQ(m.sequence, 20u);
  EXPECT_EQ(link.counters().duplicates, 1u);
  EXPECT_EQ(link.counters().old, 1u);
  robot_sends(state_bytes(23, 0.3), robot);  // gap of 2
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  EXPECT_EQ(link.counters().lost, 2u);
  EXPECT_EQ(link.counters().accepted, 2u);
}

TEST_F(HscFixture, DeclaresLossAfterKCyclesAndLatchesIt) {
  control::JointMeasurement m;
  robot_sends(state_bytes(1, 0.1), robot);
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  const auto K = static_cast<int>(link.config().session.loss_cycles);
  for (int i = 1; i < K; ++i) EXPECT_EQ(link.read(m), LinkStatus::kNoData) << i;
  EXPECT_EQ(link.read(m), LinkStatus::kLost);
  robot_sends(state_bytes(2, 0.2), robot);  // too late: the loss is latched
  EXPECT_EQ(read_settled(m), LinkStatus::kLost);
}

TEST_F(HscFixture, AJumpDropsTheSession) {
  control::JointMeasurement m;
  robot_sends(state_bytes(1, 0.1), robot);
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  robot_sends(state_bytes(1 + 1000, 0.2), robot);
  EXPECT_EQ(read_settled(m), LinkStatus::kLost);
  EXPECT_DOUBLE_EQ(link.last_state().q_rad[0], 0.1);  // the jumped packet was not used
}

TEST_F(HscFixture, AlarmAndEstopAreReportedAsErrors) {
  control::JointMeasurement m;
  robot_sends(state_bytes(5, 0.1, kHscStatusServoOn | kHscStatusEstop), robot);
  EXPECT_EQ(read_settled(m), LinkStatus::kError);
  EXPECT_DOUBLE_EQ(m.q_rad[0], 0.1);
}

TEST_F(HscFixture, NonFiniteIncrementsAreNeverSent) {
  control::Vector15d dq = control::Vector15d::Constant(1e-4);
  ASSERT_EQ(link.write(dq), LinkStatus::kOk);
  auto c = last_command();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->flags, kHscFlagMotion);
  EXPECT_DOUBLE_EQ(c->dq_rad[7], 1e-4);
  const std::uint32_t seq = c->sequence;
  dq[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(link.write(dq), LinkStatus::kRejected);
  dq[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(link.write(dq), LinkStatus::kRejected);
  EXPECT_FALSE(last_command().has_value());  // nothing reached the robot
  EXPECT_EQ(link.counters().rejected, 2u);
  ASSERT_EQ(link.send_keepalive(), LinkStatus::kOk);
  c = last_command();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->flags, 0u);
  EXPECT_EQ(c->sequence, seq + 1);  // refused writes used no sequence number
}

TEST_F(HscFixture, ConnectTimesOutWithAClearMessage) {
  try {
    link.connect(0.05);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(to_string(robot.local())), std::string::npos) << e.what();
  }
  auto c = last_command();
  ASSERT_TRUE(c.has_value());  // keep-alives only: connect never moves the robot
  EXPECT_EQ(c->flags & kHscFlagMotion, 0u);
}

std::array<std::uint8_t, kRdtRecordSize> record_bytes(std::uint32_t seq, std::int32_t fz_counts,
                                                      std::uint32_t status = 0) {
  RdtRecord r;
  r.rdt_sequence = seq;
  r.ft_sequence = seq * 3;
  r.status = status;
  r.counts[2] = fz_counts;
  std::array<std::uint8_t, kRdtRecordSize> b{};
  encode_rdt_record(r, b);
  return b;
}

struct RdtFixture : ::testing::Test {
  UdpSocket sensor{kAnyLoopback};
  UdpSocket impostor{kAnyLoopback};
  RdtFtPort port{RdtPortConfig{kAnyLoopback, sensor.local(), RdtScale{1e6, 1e6}, RdtTrackerConfig{10000, 5}, 64}};
  void send(std::span<const std::uint8_t> b, UdpSocket& from) { ASSERT_EQ(from.send_to(b, port.local()), UdpIo::kOk); }
  LinkStatus read_settled(control::FtMeasurement& m) {
    (void)::poll(nullptr, 0, 2);
    return port.read(m);
  }
};

TEST_F(RdtFixture, StartRequestsStreamingAndTheNewestRecordWins) {
  // The port's start request reaches the sensor with the RDT header and command.
  (void)port.bias();
  (void)sensor.wait_readable(20);
  std::array<std::uint8_t, 16> req{};
  std::size_t n = 0;
  UdpEndpoint from{};
  std::int64_t t = 0;
  ASSERT_EQ(sensor.receive(req, n, from, t), UdpIo::kOk);
  RdtCommand cmd{};
  std::uint32_t count = 1;
  ASSERT_EQ(decode_rdt_request(std::span<const std::uint8_t>(req.data(), n), cmd, count), RdtStatus::kOk);
  EXPECT_EQ(cmd, RdtCommand::kSetSoftwareBias);
  EXPECT_EQ(from, port.local());

  control::FtMeasurement m;
  send(record_bytes(100, 2'500'000), sensor);
  send(record_bytes(101, 3'000'000), sensor);
  send(record_bytes(99, 9'000'000), sensor);     // late: dropped
  send(record_bytes(102, 7'000'000), impostor);  // foreign: dropped
  std::array<std::uint8_t, 30> runt{};
  send(runt, sensor);  // bad length: dropped
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  EXPECT_DOUBLE_EQ(m.wrench_S[5], 3.0);  // Fz [N] of record 101
  EXPECT_EQ(m.sequence, 101u);
  EXPECT_EQ(port.counters().out_of_order, 1u);
  EXPECT_EQ(port.counters().foreign, 1u);
  EXPECT_EQ(port.counters().malformed, 1u);
  send(record_bytes(105, 1'000'000), sensor);
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  EXPECT_EQ(port.counters().lost, 3u);
}

TEST_F(RdtFixture, StaleAfterConfiguredCyclesAndErrorsFromTheStatusWord) {
  control::FtMeasurement m;
  send(record_bytes(1, 1'000'000), sensor);
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(port.read(m), LinkStatus::kNoData) << i;
  EXPECT_EQ(port.read(m), LinkStatus::kLost);
  EXPECT_DOUBLE_EQ(m.wrench_S[5], 1.0);  // untouched while stale
  send(record_bytes(2, 2'000'000, kRdtStatusError), sensor);
  EXPECT_EQ(read_settled(m), LinkStatus::kError);
  send(record_bytes(3, 2'000'000, kRdtStatusSaturation), sensor);
  ASSERT_EQ(read_settled(m), LinkStatus::kOk);
  EXPECT_TRUE(m.saturated);
}

TEST(RdtCodecSensorSide, RequestDecodeAndMeasurementRoundTrip) {
  std::array<std::uint8_t, kRdtRequestSize> req{};
  ASSERT_EQ(encode_rdt_request(RdtCommand::kStartRealTimeStreaming, 1234, req), RdtStatus::kOk);
  RdtCommand c{};
  std::uint32_t count = 0;
  ASSERT_EQ(decode_rdt_request(req, c, count), RdtStatus::kOk);
  EXPECT_EQ(c, RdtCommand::kStartRealTimeStreaming);
  EXPECT_EQ(count, 1234u);
  req[0] = 0x99;
  EXPECT_EQ(decode_rdt_request(req, c, count), RdtStatus::kBadCommand);
  EXPECT_EQ(decode_rdt_request(std::span<const std::uint8_t>(req.data(), 7), c, count), RdtStatus::kBadLength);

  control::FtMeasurement m;
  m.wrench_S << 0.1, -0.2, 0.3, 10.5, -20.25, 30.0;
  RdtRecord r;
  ASSERT_EQ(measurement_to_rdt(m, RdtScale{1e6, 1e6}, r), RdtStatus::kOk);
  EXPECT_EQ(r.counts[0], 10'500'000);  // Fx first on the wire
  EXPECT_EQ(r.counts[3], 100'000);     // Tx
  control::FtMeasurement back;
  ASSERT_EQ(rdt_to_measurement(r, RdtScale{1e6, 1e6}, back), RdtStatus::kOk);
  EXPECT_LT((back.wrench_S - m.wrench_S).cwiseAbs().maxCoeff(), 1e-6);
  m.wrench_S[3] = 5000.0;  // 5e9 counts: saturates, flagged
  ASSERT_EQ(measurement_to_rdt(m, RdtScale{1e6, 1e6}, r), RdtStatus::kOk);
  EXPECT_EQ(r.counts[0], std::numeric_limits<std::int32_t>::max());
  EXPECT_NE(r.status & kRdtStatusSaturation, 0u);
}

}  // namespace
}  // namespace dualarm::drivers
