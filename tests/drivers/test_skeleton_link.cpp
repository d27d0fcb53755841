// UdpSkeletonSource against a hand-driven tracker on loopback: accepted frames, the source filter,
// stale / out-of-order / NaN / bad-CRC / other-body datagrams dropped and counted, the newest of
// many kept, the clock offset, and loss after the timeout.
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_link.hpp>
#include <dualarm/drivers/udp.hpp>

#include <gtest/gtest.h>

#include <poll.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace dualarm::drivers {
namespace {

using control::LinkStatus;
using control::SkeletonFrame;
using control::SkeletonJoint;

constexpr UdpEndpoint kAny{0x7F000001U, 0};

void sleep_ms(int ms) { (void)::poll(nullptr, 0, ms); }

struct Datagram {
  std::array<std::uint8_t, kSkeletonMaxDatagramSize> bytes{};
  std::size_t size = 0;
  std::span<const std::uint8_t> span() const { return {bytes.data(), size}; }
};

// A canonical frame whose left hand's x is `marker` (to tell frames apart).
Datagram make(std::uint32_t seq, float marker, std::int64_t capture_ns, std::int64_t send_ns, std::uint32_t body = 1,
              SkeletonJointSet set = SkeletonJointSet::kCanonical) {
  SkeletonFrame f;
  for (std::size_t j = 0; j < 16; ++j) {
    f.p_KJ_K[j] = control::Vector3d(0.01 * static_cast<double>(j), 1.0, 2.0);
    f.confidence[j] = 1.0;
  }
  f.p_KJ_K[static_cast<std::size_t>(SkeletonJoint::kHandLeft)].x() = static_cast<double>(marker);
  f.sequence = seq;
  f.body_id = body;
  f.t_capture_ns = capture_ns;
  SkeletonDatagram d;
  EXPECT_TRUE(canonical_to_skeleton(f, set, d));
  d.send_ns = send_ns;
  Datagram out;
  EXPECT_EQ(encode_skeleton(d, out.bytes, out.size), SkeletonStatus::kOk);
  return out;
}

struct SkeletonLinkFixture : ::testing::Test {
  UdpSocket tracker{kAny};
  UdpSocket impostor{kAny};
  SkeletonLinkConfig config() const {
    SkeletonLinkConfig c;
    c.local = kAny;
    c.source = tracker.local();
    c.timeout_ns = 200'000'000;
    return c;
  }
  UdpSkeletonSource link{config()};

  void send(const Datagram& d, UdpSocket& from) { ASSERT_EQ(from.send_to(d.span(), link.local()), UdpIo::kOk); }
  void send(const Datagram& d) { send(d, tracker); }
  // A fresh frame: captured 30 ms ago on this host's clock (the sender shares it on loopback).
  Datagram fresh(std::uint32_t seq, float marker, std::uint32_t body = 1) {
    const std::int64_t now = monotonic_ns();
    return make(seq, marker, now - 30'000'000, now, body);
  }
  LinkStatus read_settled(SkeletonFrame& f) {
    sleep_ms(3);
    return link.read(f);
  }
  float hand_x(const SkeletonFrame& f) const { return static_cast<float>(f.p(SkeletonJoint::kHandLeft).x()); }
};

TEST_F(SkeletonLinkFixture, AcceptsAFrameAndMapsItToTheLocalClock) {
  SkeletonFrame f;
  EXPECT_EQ(link.read(f), LinkStatus::kNoData);
  const std::int64_t now = monotonic_ns();
  send(make(5, 0.5F, now - 40'000'000, now));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(hand_x(f), 0.5F);
  EXPECT_EQ(f.sequence, 5U);
  EXPECT_EQ(f.body_id, 1U);
  EXPECT_EQ(link.counters().accepted, 1U);
  EXPECT_EQ(link.counters().received, 1U);
  // Loopback, one clock: the offset is the (tiny) delivery delay, the capture time is kept.
  EXPECT_GE(link.clock_offset_ns(), 0);
  EXPECT_LT(link.clock_offset_ns(), 20'000'000);
  EXPECT_NEAR(static_cast<double>(f.t_capture_ns - (now - 40'000'000)), 0.0, 20e6);
  EXPECT_NEAR(static_cast<double>(link.last_age_ns()), 40e6, 1e6);
  EXPECT_EQ(link.read(f), LinkStatus::kNoData);  // nothing new
}

TEST_F(SkeletonLinkFixture, ForeignSourceIsCountedAndIgnored) {
  SkeletonFrame f;
  send(fresh(1, 0.1F), impostor);
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().foreign, 1U);
  EXPECT_EQ(link.counters().accepted, 0U);
  send(fresh(2, 0.2F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(hand_x(f), 0.2F);
}

TEST_F(SkeletonLinkFixture, StaleFramesAreDroppedAndCounted) {
  SkeletonFrame f;
  const std::int64_t now = monotonic_ns();
  send(make(1, 0.1F, now - 200'000'000, now));  // captured 200 ms before it was sent
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().stale, 1U);
  send(fresh(2, 0.2F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(f.sequence, 2U);
}

TEST_F(SkeletonLinkFixture, OutOfOrderNanAndBadCrcAreDropped) {
  SkeletonFrame f;
  send(fresh(10, 0.1F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  send(fresh(9, 0.9F));   // older
  send(fresh(10, 0.9F));  // duplicate
  Datagram nan = fresh(11, 0.9F);
  {
    // Rebuild with a NaN coordinate: the encoder refuses it, so patch the bytes and re-seal.
    SkeletonDatagram d;
    ASSERT_EQ(decode_skeleton(nan.span(), d), SkeletonStatus::kOk);
    const float q = std::numeric_limits<float>::quiet_NaN();
    std::uint32_t u = 0;
    std::memcpy(&u, &q, 4);
    for (int i = 0; i < 4; ++i)
      nan.bytes[kSkeletonHeaderSize + 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (8 * i));
    const std::uint32_t crc = crc32_iso_hdlc(std::span<const std::uint8_t>(nan.bytes.data(), nan.size - 4));
    for (int i = 0; i < 4; ++i)
      nan.bytes[nan.size - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (8 * i));
    ASSERT_EQ(decode_skeleton(nan.span(), d), SkeletonStatus::kNonFinite);
  }
  send(nan);
  Datagram bad = fresh(12, 0.9F);
  bad.bytes[50] ^= 0x10;
  send(bad);
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(hand_x(f), 0.1F);  // untouched
  EXPECT_EQ(link.counters().out_of_order, 2U);
  EXPECT_EQ(link.counters().non_finite, 1U);
  EXPECT_EQ(link.counters().malformed[static_cast<std::size_t>(SkeletonStatus::kNonFinite)], 1U);
  EXPECT_EQ(link.counters().malformed[static_cast<std::size_t>(SkeletonStatus::kBadChecksum)], 1U);
  EXPECT_EQ(link.counters().malformed_total, 2U);
  std::array<std::uint8_t, 7> runt{'D', 'A', 'S', 'K', 1, 0, 0};
  ASSERT_EQ(tracker.send_to(runt, link.local()), UdpIo::kOk);
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().malformed[static_cast<std::size_t>(SkeletonStatus::kTooShort)], 1U);
  // Sequence wraps: newer is "ahead by less than 2^31" on the uint32 circle, so 0xFFFFFFFF -> 0 is newer.
  send(fresh(0xFFFFFFFFU, 0.9F));  // 11 behind 10 on the circle: out of order
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().out_of_order, 3U);
  send(fresh(0x80000005U, 0.2F));  // 2^31 - 5 ahead of 10: newer
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  send(fresh(0xFFFFFFFFU, 0.3F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  send(fresh(0, 0.4F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(hand_x(f), 0.4F);
  EXPECT_EQ(link.counters().accepted, 4U);
}

TEST_F(SkeletonLinkFixture, KeepsTheNewestOfMany) {
  SkeletonFrame f;
  for (std::uint32_t s = 1; s <= 6; ++s) send(fresh(s, 0.1F * static_cast<float>(s)));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(f.sequence, 6U);
  EXPECT_EQ(hand_x(f), 0.6F);
  EXPECT_EQ(link.counters().accepted, 6U);
  EXPECT_EQ(link.counters().superseded, 5U);
  // Bounded: more pending than max_datagrams_per_read are drained over several reads.
  for (std::uint32_t s = 7; s < 7 + 20; ++s) send(fresh(s, 1.0F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(f.sequence, 6U + 16U);
  ASSERT_EQ(link.read(f), LinkStatus::kOk);
  EXPECT_EQ(f.sequence, 26U);
}

TEST_F(SkeletonLinkFixture, FollowsTheFirstBodyUntilLostThenTheNext) {
  SkeletonFrame f;
  send(fresh(1, 0.1F, 7));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  send(fresh(2, 0.2F, 8));  // another person walks in
  EXPECT_EQ(read_settled(f), LinkStatus::kNoData);
  EXPECT_EQ(link.counters().body_switch, 1U);
  EXPECT_EQ(link.body_id(), 7U);
  sleep_ms(250);  // > timeout 200 ms: lost
  EXPECT_EQ(link.read(f), LinkStatus::kLost);
  EXPECT_EQ(link.read(f), LinkStatus::kLost);
  EXPECT_EQ(link.counters().lost_events, 1U);
  EXPECT_FALSE(link.has_body());
  send(fresh(1, 0.3F, 8));  // the new body is followed, its sequence starts afresh
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  EXPECT_EQ(f.body_id, 8U);
  EXPECT_EQ(hand_x(f), 0.3F);
}

TEST_F(SkeletonLinkFixture, LossAfterTheTimeoutEvenWhenOnlyStaleFramesArrive) {
  SkeletonFrame f;
  send(fresh(1, 0.1F));
  ASSERT_EQ(read_settled(f), LinkStatus::kOk);
  for (int i = 0; i < 6; ++i) {
    const std::int64_t now = monotonic_ns();
    send(make(2 + static_cast<std::uint32_t>(i), 0.2F, now - 300'000'000, now));
    sleep_ms(50);
    const LinkStatus st = link.read(f);
    EXPECT_NE(st, LinkStatus::kOk);
  }
  EXPECT_EQ(link.read(f), LinkStatus::kLost);  // 300 ms > 200 ms without an accepted frame
  EXPECT_GE(link.counters().stale, 5U);
  send(fresh(20, 0.5F));
  EXPECT_EQ(read_settled(f), LinkStatus::kOk);  // recovers
}

TEST(SkeletonLink, LostBeforeAnyFrameAndOtherLayoutsAndSenderClock) {
  UdpSocket tracker(kAny);
  SkeletonLinkConfig c;
  c.local = kAny;
  c.source = {0x7F000001U, 0};  // any port on 127.0.0.1
  c.timeout_ns = 100'000'000;
  UdpSkeletonSource link(c);
  SkeletonFrame f;
  EXPECT_EQ(link.read(f), LinkStatus::kNoData);
  sleep_ms(120);
  EXPECT_EQ(link.read(f), LinkStatus::kLost);
  // A MediaPipe sender whose clock is 5 s ahead of ours.
  const std::int64_t now = monotonic_ns();
  const std::int64_t ahead = 5'000'000'000;
  const Datagram d = make(3, 0.25F, now - 33'000'000 + ahead, now + ahead, 1, SkeletonJointSet::kMediaPipePose);
  ASSERT_EQ(tracker.send_to(d.span(), link.local()), UdpIo::kOk);
  sleep_ms(3);
  ASSERT_EQ(link.read(f), LinkStatus::kOk);
  EXPECT_EQ(link.last_joint_set(), SkeletonJointSet::kMediaPipePose);
  EXPECT_FLOAT_EQ(static_cast<float>(f.p(SkeletonJoint::kHandLeft).x()), 0.25F);
  EXPECT_NEAR(static_cast<double>(link.clock_offset_ns() + ahead), 0.0, 20e6);
  EXPECT_NEAR(static_cast<double>(f.t_capture_ns - (now - 33'000'000)), 0.0, 20e6);  // on our clock
}

TEST(SkeletonLink, RejectsABadConfig) {
  SkeletonLinkConfig c;
  c.local = kAny;
  c.timeout_ns = 0;
  EXPECT_THROW(UdpSkeletonSource{c}, std::invalid_argument);
  c.timeout_ns = 1;
  c.offset_window = 0;
  EXPECT_THROW(UdpSkeletonSource{c}, std::invalid_argument);
}

}  // namespace
}  // namespace dualarm::drivers
