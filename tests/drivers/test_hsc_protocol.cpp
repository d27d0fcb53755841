// HSC wire format and session rules. The byte vectors below are written by hand from
// docs/protocols.md (offsets and little-endian values), not produced by the encoder; their CRC-32
// words were computed independently (Python zlib.crc32 over the same bytes).
#include <dualarm/drivers/hsc_protocol.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string_view>

namespace dualarm::drivers {
namespace {

template <std::size_t N>
void put(std::array<std::uint8_t, N>& v, std::size_t offset, std::initializer_list<std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) v.at(offset++) = b;
}

// Command: sequence 0x01020304, flags = motion, dq[0] = 1.0, dq[1] = -0.5, dq[14] = 0.25 rad.
std::array<std::uint8_t, kHscCommandSize> command_vector() {
  std::array<std::uint8_t, kHscCommandSize> v{};
  put(v, 0, {0x44, 0x41, 0x48, 0x53, 0x01, 0x00, 0x01, 0x00, 0x90, 0x00, 0x00, 0x00});  // header, length 144
  put(v, 12, {0x04, 0x03, 0x02, 0x01});                                                 // sequence
  put(v, 16, {0x01, 0x00, 0x00, 0x00});                                                 // flags
  put(v, 20, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F});                         // dq[0] = 1.0
  put(v, 28, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xE0, 0xBF});                         // dq[1] = -0.5
  put(v, 132, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xD0, 0x3F});                        // dq[14] = 0.25
  put(v, 140, {0x2E, 0x5C, 0x8E, 0x0F});                                                // crc 0x0F8E5C2E
  return v;
}

HscCommand command_value() {
  HscCommand c;
  c.sequence = 0x01020304U;
  c.flags = kHscFlagMotion;
  c.dq_rad[0] = 1.0;
  c.dq_rad[1] = -0.5;
  c.dq_rad[14] = 0.25;
  return c;
}

// State: echoed 0xFFFFFFFF, robot 42, status servo_on|hsc_active, q[0] = 1.5, q[14] = -2.0,
// applied_dq[0] = 2^-10 rad.
std::array<std::uint8_t, kHscStateSize> state_vector() {
  std::array<std::uint8_t, kHscStateSize> v{};
  put(v, 0, {0x44, 0x41, 0x48, 0x53, 0x01, 0x00, 0x02, 0x00, 0x10, 0x01, 0x00, 0x00});  // header, length 272
  put(v, 12, {0xFF, 0xFF, 0xFF, 0xFF});                                                 // echoed_sequence
  put(v, 16, {0x2A, 0x00, 0x00, 0x00});                                                 // robot_sequence
  put(v, 20, {0x03, 0x00, 0x00, 0x00});                                                 // status
  put(v, 24, {0x00, 0x00, 0x00, 0x00});                                                 // alarm_code
  put(v, 28, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF8, 0x3F});                         // q[0] = 1.5
  put(v, 140, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xC0});                        // q[14] = -2.0
  put(v, 148, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x50, 0x3F});                        // applied_dq[0]
  put(v, 268, {0x00, 0x9B, 0x18, 0x6D});                                                // crc 0x6D189B00
  return v;
}

HscState state_value() {
  HscState s;
  s.echoed_sequence = 0xFFFFFFFFU;
  s.robot_sequence = 42;
  s.status = kHscStatusServoOn | kHscStatusHscActive;
  s.q_rad[0] = 1.5;
  s.q_rad[14] = -2.0;
  s.applied_dq_rad[0] = 0.0009765625;
  return s;
}

TEST(HscCrc, CheckValueOfCrc32IsoHdlc) {
  constexpr std::string_view kCheck = "123456789";
  std::array<std::uint8_t, 9> b{};
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(kCheck[i]);
  EXPECT_EQ(crc32_iso_hdlc(b), 0xCBF43926U);
  EXPECT_EQ(crc32_iso_hdlc({}), 0x00000000U);
}

TEST(HscProtocol, EncodeCommandIsByteExact) {
  std::array<std::uint8_t, kHscCommandSize> out{};
  ASSERT_EQ(encode_command(command_value(), out), HscStatus::kOk);
  EXPECT_EQ(out, command_vector());
}

TEST(HscProtocol, DecodeCommandFromHandVector) {
  const auto v = command_vector();
  HscCommand c;
  ASSERT_EQ(decode_command(v, c), HscStatus::kOk);
  EXPECT_EQ(c.sequence, 0x01020304U);
  EXPECT_EQ(c.flags, kHscFlagMotion);
  EXPECT_EQ(c.dq_rad[0], 1.0);
  EXPECT_EQ(c.dq_rad[1], -0.5);
  EXPECT_EQ(c.dq_rad[14], 0.25);
  for (int j = 2; j < 14; ++j) EXPECT_EQ(c.dq_rad[j], 0.0) << j;
  HscMessageType type{};
  ASSERT_EQ(peek_type(v, type), HscStatus::kOk);
  EXPECT_EQ(type, HscMessageType::kCommand);
}

TEST(HscProtocol, EncodeStateIsByteExact) {
  std::array<std::uint8_t, kHscStateSize> out{};
  ASSERT_EQ(encode_state(state_value(), out), HscStatus::kOk);
  EXPECT_EQ(out, state_vector());
}

TEST(HscProtocol, DecodeStateFromHandVector) {
  const auto v = state_vector();
  HscState s;
  ASSERT_EQ(decode_state(v, s), HscStatus::kOk);
  EXPECT_EQ(s.echoed_sequence, 0xFFFFFFFFU);
  EXPECT_EQ(s.robot_sequence, 42U);
  EXPECT_EQ(s.status, kHscStatusServoOn | kHscStatusHscActive);
  EXPECT_EQ(s.alarm_code, 0U);
  EXPECT_EQ(s.q_rad[0], 1.5);
  EXPECT_EQ(s.q_rad[14], -2.0);
  EXPECT_EQ(s.applied_dq_rad[0], 0.0009765625);
  HscMessageType type{};
  ASSERT_EQ(peek_type(v, type), HscStatus::kOk);
  EXPECT_EQ(type, HscMessageType::kState);
}

TEST(HscProtocol, RoundTripsArbitraryValues) {
  HscCommand c;
  c.sequence = 0xFFFFFFFEU;
  c.flags = kHscFlagMotion | kHscFlagSessionStart;
  HscState s;
  s.echoed_sequence = 7;
  s.robot_sequence = 0x80000000U;
  s.status = kHscStatusMask;
  s.alarm_code = 4321;
  for (int j = 0; j < kHscJoints; ++j) {
    c.dq_rad[j] = 1e-6 * (j - 7) + 1e-17 * j;
    s.q_rad[j] = -3.1 + 0.41 * j;
    s.applied_dq_rad[j] = std::numeric_limits<double>::denorm_min() * j;
  }
  std::array<std::uint8_t, kHscMaxPacketSize> buf{};
  ASSERT_EQ(encode_command(c, buf), HscStatus::kOk);
  HscCommand c2;
  ASSERT_EQ(decode_command(std::span(buf).first(kHscCommandSize), c2), HscStatus::kOk);
  EXPECT_EQ(c2.sequence, c.sequence);
  EXPECT_EQ(c2.flags, c.flags);
  EXPECT_EQ(c2.dq_rad, c.dq_rad);
  ASSERT_EQ(encode_state(s, buf), HscStatus::kOk);
  HscState s2;
  ASSERT_EQ(decode_state(buf, s2), HscStatus::kOk);
  EXPECT_EQ(s2.echoed_sequence, s.echoed_sequence);
  EXPECT_EQ(s2.robot_sequence, s.robot_sequence);
  EXPECT_EQ(s2.status, s.status);
  EXPECT_EQ(s2.alarm_code, s.alarm_code);
  EXPECT_EQ(s2.q_rad, s.q_rad);
  EXPECT_EQ(s2.applied_dq_rad, s.applied_dq_rad);
}

TEST(HscProtocol, KeepAliveIsAllZeroFlagsAndIncrements) {
  HscCommand keep;
  keep.sequence = 5;
  std::array<std::uint8_t, kHscCommandSize> out{};
  ASSERT_EQ(encode_command(keep, out), HscStatus::kOk);
  keep.dq_rad[3] = 1e-9;
  EXPECT_EQ(encode_command(keep, out), HscStatus::kBadKeepAlive);
}

// Rewrites the CRC after a field was altered, so that the check under test is the one reached.
template <std::size_t N>
void fix_crc(std::array<std::uint8_t, N>& v) {
  const std::uint32_t c = crc32_iso_hdlc(std::span<const std::uint8_t>(v).first(N - 4));
  put(v, N - 4,
      {static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(c >> 8), static_cast<std::uint8_t>(c >> 16),
       static_cast<std::uint8_t>(c >> 24)});
}

TEST(HscProtocol, EveryDecodeErrorHasItsOwnCode) {
  HscCommand c;
  HscState s;
  {  // shorter than a header
    const auto v = command_vector();
    EXPECT_EQ(decode_command(std::span(v).first(11), c), HscStatus::kTruncated);
  }
  {
    auto v = command_vector();
    v[0] = 0x45;
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadMagic);
  }
  {
    auto v = command_vector();
    v[4] = 0x02;
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadVersion);
  }
  {
    auto v = command_vector();
    v[6] = 0x03;
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadType);
  }
  {  // a valid state is the wrong type for decode_command, and vice versa
    EXPECT_EQ(decode_command(state_vector(), c), HscStatus::kBadType);
    EXPECT_EQ(decode_state(command_vector(), s), HscStatus::kBadType);
  }
  {  // length field disagrees
    auto v = command_vector();
    v[8] = 0x91;
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadLength);
  }
  {  // datagram size disagrees (one byte cut, one byte extra)
    const auto v = command_vector();
    EXPECT_EQ(decode_command(std::span(v).first(kHscCommandSize - 1), c), HscStatus::kBadLength);
    std::array<std::uint8_t, kHscCommandSize + 1> longer{};
    for (std::size_t i = 0; i < v.size(); ++i) longer[i] = v[i];
    EXPECT_EQ(decode_command(longer, c), HscStatus::kBadLength);
  }
  {  // one flipped bit anywhere in the body
    auto v = command_vector();
    v[60] ^= 0x10;
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadChecksum);
    auto w = command_vector();
    w[143] ^= 0x01;
    EXPECT_EQ(decode_command(w, c), HscStatus::kBadChecksum);
  }
  {  // reserved header field
    auto v = command_vector();
    v[10] = 1;
    fix_crc(v);
    EXPECT_EQ(decode_command(v, c), HscStatus::kReservedBits);
  }
  {  // unknown flag
    auto v = command_vector();
    v[16] = 0x09;
    fix_crc(v);
    EXPECT_EQ(decode_command(v, c), HscStatus::kReservedBits);
  }
  {  // unknown status bit
    auto v = state_vector();
    v[20] = 0x83;
    fix_crc(v);
    EXPECT_EQ(decode_state(v, s), HscStatus::kReservedBits);
  }
  {  // keep-alive (flags 0) with an increment
    auto v = command_vector();
    v[16] = 0x00;
    fix_crc(v);
    EXPECT_EQ(decode_command(v, c), HscStatus::kBadKeepAlive);
  }
  {  // NaN in dq[1]: 0x7FF8000000000000
    auto v = command_vector();
    put(v, 28, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF8, 0x7F});
    fix_crc(v);
    EXPECT_EQ(decode_command(v, c), HscStatus::kNonFinite);
  }
  {  // -Inf in applied_dq[0]: 0xFFF0000000000000
    auto v = state_vector();
    put(v, 148, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0xFF});
    fix_crc(v);
    EXPECT_EQ(decode_state(v, s), HscStatus::kNonFinite);
  }
  // `out` untouched on failure.
  EXPECT_EQ(c.sequence, 0U);
  EXPECT_EQ(s.robot_sequence, 0U);
}

TEST(HscProtocol, EncodeRefusesBadInputAndSmallBuffers) {
  std::array<std::uint8_t, kHscStateSize> buf{};
  HscCommand c = command_value();
  EXPECT_EQ(encode_command(c, std::span(buf).first(kHscCommandSize - 1)), HscStatus::kTruncated);
  c.dq_rad[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_command(c, buf), HscStatus::kNonFinite);
  c = command_value();
  c.flags = 1U << 7;
  EXPECT_EQ(encode_command(c, buf), HscStatus::kReservedBits);
  HscState s = state_value();
  EXPECT_EQ(encode_state(s, std::span(buf).first(kHscStateSize - 1)), HscStatus::kTruncated);
  s.q_rad[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(encode_state(s, buf), HscStatus::kNonFinite);
  s = state_value();
  s.status = 1U << 31;
  EXPECT_EQ(encode_state(s, buf), HscStatus::kReservedBits);
}

// ---- session rules -------------------------------------------------------------------------------

TEST(HscSequenceTracker, WaitsThenAcceptsInOrder) {
  HscSequenceTracker t;
  EXPECT_EQ(t.end_cycle(), HscLinkState::kWaiting);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kWaiting);  // no loss counting before the first packet
  EXPECT_EQ(t.on_packet(100), HscSeqResult::kFirst);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kOk);
  EXPECT_EQ(t.on_packet(101), HscSeqResult::kAccepted);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kOk);
  EXPECT_EQ(t.accepted(), 2U);
  EXPECT_EQ(t.lost_packets(), 0U);
}

TEST(HscSequenceTracker, DuplicateAndOldAreIgnored) {
  HscSequenceTracker t;
  ASSERT_EQ(t.on_packet(10), HscSeqResult::kFirst);
  EXPECT_EQ(t.on_packet(10), HscSeqResult::kDuplicate);
  EXPECT_EQ(t.on_packet(9), HscSeqResult::kOld);
  EXPECT_EQ(t.on_packet(12), HscSeqResult::kAccepted);  // 11 lost
  EXPECT_EQ(t.on_packet(11), HscSeqResult::kOld);       // late 11 arrives after 12
  EXPECT_EQ(t.last_sequence(), 12U);
  EXPECT_EQ(t.duplicates(), 1U);
  EXPECT_EQ(t.old_packets(), 2U);
  EXPECT_EQ(t.lost_packets(), 1U);
}

TEST(HscSequenceTracker, WrapsAroundAt2To32) {
  HscSequenceTracker t;
  ASSERT_EQ(t.on_packet(0xFFFFFFFEU), HscSeqResult::kFirst);
  EXPECT_EQ(t.on_packet(0xFFFFFFFFU), HscSeqResult::kAccepted);
  EXPECT_EQ(t.on_packet(0x00000000U), HscSeqResult::kAccepted);
  EXPECT_EQ(t.on_packet(0xFFFFFFFFU), HscSeqResult::kOld);  // behind across the wrap
  EXPECT_EQ(t.on_packet(0x00000002U), HscSeqResult::kAccepted);
  EXPECT_EQ(t.lost_packets(), 1U);
  EXPECT_EQ(t.old_packets(), 1U);
  EXPECT_EQ(t.last_sequence(), 2U);
}

TEST(HscSequenceTracker, JumpBeyondBoundDropsTheSession) {
  HscSequenceTracker t(HscSessionConfig{.max_jump = 50, .loss_cycles = 20});
  ASSERT_EQ(t.on_packet(0xFFFFFFF0U), HscSeqResult::kFirst);
  EXPECT_EQ(t.on_packet(0xFFFFFFF0U + 50U), HscSeqResult::kAccepted);  // exactly the bound, across wrap
  EXPECT_EQ(t.lost_packets(), 49U);
  EXPECT_EQ(t.on_packet(0xFFFFFFF0U + 50U + 51U), HscSeqResult::kJump);
  EXPECT_EQ(t.state(), HscLinkState::kDropped);
  EXPECT_EQ(t.on_packet(0xFFFFFFF0U + 51U), HscSeqResult::kDropped);  // latched
  EXPECT_EQ(t.end_cycle(), HscLinkState::kDropped);
  t.reset();
  EXPECT_EQ(t.end_cycle(), HscLinkState::kWaiting);
  EXPECT_EQ(t.on_packet(7), HscSeqResult::kFirst);
}

TEST(HscSequenceTracker, KMissedCyclesIsLinkLoss) {
  HscSequenceTracker t(HscSessionConfig{.max_jump = 50, .loss_cycles = 20});
  ASSERT_EQ(t.on_packet(1), HscSeqResult::kFirst);
  ASSERT_EQ(t.end_cycle(), HscLinkState::kOk);
  for (int k = 1; k < 20; ++k) EXPECT_EQ(t.end_cycle(), HscLinkState::kMissed) << k;
  EXPECT_EQ(t.missed_cycles(), 19U);
  // A packet on the 20th cycle saves the link and restarts the count.
  EXPECT_EQ(t.on_packet(2), HscSeqResult::kAccepted);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kOk);
  EXPECT_EQ(t.missed_cycles(), 0U);
  for (int k = 1; k < 20; ++k) EXPECT_EQ(t.end_cycle(), HscLinkState::kMissed) << k;
  EXPECT_EQ(t.end_cycle(), HscLinkState::kLost);  // 20th missed cycle
  EXPECT_EQ(t.on_packet(3), HscSeqResult::kDropped);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kLost);  // latched
}

TEST(HscSequenceTracker, DuplicatesDoNotKeepTheLinkAlive) {
  HscSequenceTracker t(HscSessionConfig{.max_jump = 50, .loss_cycles = 3});
  ASSERT_EQ(t.on_packet(1), HscSeqResult::kFirst);
  ASSERT_EQ(t.end_cycle(), HscLinkState::kOk);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(t.on_packet(1), HscSeqResult::kDuplicate);
    EXPECT_EQ(t.end_cycle(), HscLinkState::kMissed);
  }
  EXPECT_EQ(t.on_packet(0), HscSeqResult::kOld);
  EXPECT_EQ(t.end_cycle(), HscLinkState::kLost);
}

}  // namespace
}  // namespace dualarm::drivers
