// ATI Net F/T RDT. Byte vectors written by hand from the RDT description (big-endian fields).
#include <dualarm/drivers/ati_rdt.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>

namespace dualarm::drivers {
namespace {

using Bytes8 = std::array<std::uint8_t, kRdtRequestSize>;

TEST(AtiRdt, RequestsAreByteExact) {
  Bytes8 out{};
  ASSERT_EQ(encode_rdt_request(RdtCommand::kStartRealTimeStreaming, 0, out), RdtStatus::kOk);
  EXPECT_EQ(out, (Bytes8{0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(encode_rdt_request(RdtCommand::kStopStreaming, 0, out), RdtStatus::kOk);
  EXPECT_EQ(out, (Bytes8{0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(encode_rdt_request(RdtCommand::kSetSoftwareBias, 0, out), RdtStatus::kOk);
  EXPECT_EQ(out, (Bytes8{0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(encode_rdt_request(RdtCommand::kStartRealTimeStreaming, 0x01020304U, out), RdtStatus::kOk);
  EXPECT_EQ(out, (Bytes8{0x12, 0x34, 0x00, 0x02, 0x01, 0x02, 0x03, 0x04}));
  EXPECT_EQ(encode_rdt_request(static_cast<RdtCommand>(0x0001), 0, out), RdtStatus::kBadCommand);
}

// rdt_sequence 1, ft_sequence 0xABCD, status 0x80020000 (error + saturation),
// Fx 1,500,000  Fy -2,000,000  Fz 0  Tx 250,000  Ty -1  Tz INT32_MAX.
constexpr std::array<std::uint8_t, kRdtRecordSize> kRecord{
    0x00, 0x00, 0x00, 0x01,  // rdt_sequence
    0x00, 0x00, 0xAB, 0xCD,  // ft_sequence
    0x80, 0x02, 0x00, 0x00,  // status
    0x00, 0x16, 0xE3, 0x60,  // Fx
    0xFF, 0xE1, 0x7B, 0x80,  // Fy
    0x00, 0x00, 0x00, 0x00,  // Fz
    0x00, 0x03, 0xD0, 0x90,  // Tx
    0xFF, 0xFF, 0xFF, 0xFF,  // Ty
    0x7F, 0xFF, 0xFF, 0xFF,  // Tz
};

TEST(AtiRdt, DecodesTheHandWrittenRecord) {
  RdtRecord r;
  ASSERT_EQ(decode_rdt_record(kRecord, r), RdtStatus::kOk);
  EXPECT_EQ(r.rdt_sequence, 1U);
  EXPECT_EQ(r.ft_sequence, 0xABCDU);
  EXPECT_EQ(r.status, 0x80020000U);
  EXPECT_EQ(r.counts, (std::array<std::int32_t, 6>{1'500'000, -2'000'000, 0, 250'000, -1, 2147483647}));
}

TEST(AtiRdt, RejectsWrongLengths) {
  RdtRecord r;
  r.rdt_sequence = 99;
  EXPECT_EQ(decode_rdt_record(std::span(kRecord).first(35), r), RdtStatus::kBadLength);
  std::array<std::uint8_t, 37> longer{};
  EXPECT_EQ(decode_rdt_record(longer, r), RdtStatus::kBadLength);
  EXPECT_EQ(decode_rdt_record({}, r), RdtStatus::kBadLength);
  EXPECT_EQ(r.rdt_sequence, 99U);  // untouched
}

TEST(AtiRdt, ConvertsCountsToTorqueThenForce) {
  RdtRecord r;
  ASSERT_EQ(decode_rdt_record(kRecord, r), RdtStatus::kOk);
  control::FtMeasurement m;
  ASSERT_EQ(rdt_to_measurement(r, RdtScale{}, m), RdtStatus::kOk);  // 1e6 counts per unit
  EXPECT_DOUBLE_EQ(m.wrench_S[0], 0.25);                            // Tx [N m]
  EXPECT_DOUBLE_EQ(m.wrench_S[1], -1e-6);                           // Ty
  EXPECT_DOUBLE_EQ(m.wrench_S[2], 2147.483647);                     // Tz
  EXPECT_DOUBLE_EQ(m.wrench_S[3], 1.5);                             // Fx [N]
  EXPECT_DOUBLE_EQ(m.wrench_S[4], -2.0);                            // Fy
  EXPECT_DOUBLE_EQ(m.wrench_S[5], 0.0);                             // Fz
  EXPECT_EQ(m.sequence, 1U);
  EXPECT_TRUE(m.saturated);

  // Different counts per force and torque (e.g. an Axia80: 1,000,000 / 1,000,000 default, but
  // configurable).
  ASSERT_EQ(rdt_to_measurement(r, RdtScale{.counts_per_force = 500'000.0, .counts_per_torque = 250'000.0}, m),
            RdtStatus::kOk);
  EXPECT_DOUBLE_EQ(m.wrench_S[0], 1.0);
  EXPECT_DOUBLE_EQ(m.wrench_S[3], 3.0);
  EXPECT_DOUBLE_EQ(m.wrench_S[4], -4.0);

  control::FtMeasurement untouched;
  EXPECT_EQ(rdt_to_measurement(r, RdtScale{.counts_per_force = 0.0, .counts_per_torque = 1.0}, untouched),
            RdtStatus::kBadScale);
  EXPECT_EQ(rdt_to_measurement(
                r, RdtScale{.counts_per_force = 1.0, .counts_per_torque = std::numeric_limits<double>::quiet_NaN()},
                untouched),
            RdtStatus::kBadScale);
  EXPECT_EQ(untouched.wrench_S.norm(), 0.0);
}

TEST(AtiRdt, StatusBits) {
  const RdtStatusBits none = decode_rdt_status(0);
  EXPECT_FALSE(none.error || none.saturation || none.monitor_latched);
  const RdtStatusBits err = decode_rdt_status(0x80000000U);
  EXPECT_TRUE(err.error);
  EXPECT_FALSE(err.saturation);
  const RdtStatusBits sat = decode_rdt_status(0x00020000U);
  EXPECT_TRUE(sat.saturation);
  EXPECT_FALSE(sat.error || sat.monitor_latched);
  const RdtStatusBits mon = decode_rdt_status(0x00010000U);
  EXPECT_TRUE(mon.monitor_latched);
  EXPECT_FALSE(mon.error || mon.saturation);
  const RdtStatusBits other = decode_rdt_status(0x0000FFFFU);  // unrelated bits are only kept raw
  EXPECT_FALSE(other.error || other.saturation || other.monitor_latched);
  EXPECT_EQ(other.raw, 0x0000FFFFU);
}

TEST(RdtSequenceTracker, CountsLostAndOutOfOrder) {
  RdtSequenceTracker t;
  EXPECT_EQ(t.on_record(100), RdtSeqResult::kFirst);
  EXPECT_EQ(t.on_record(101), RdtSeqResult::kInOrder);
  EXPECT_EQ(t.on_record(104), RdtSeqResult::kGap);  // 102, 103 lost
  EXPECT_EQ(t.on_record(103), RdtSeqResult::kOutOfOrder);
  EXPECT_EQ(t.on_record(104), RdtSeqResult::kOutOfOrder);  // duplicate
  EXPECT_EQ(t.on_record(105), RdtSeqResult::kInOrder);
  EXPECT_EQ(t.received(), 4U);
  EXPECT_EQ(t.lost(), 2U);
  EXPECT_EQ(t.out_of_order(), 2U);
  EXPECT_EQ(t.last_sequence(), 105U);
}

TEST(RdtSequenceTracker, WrapsAroundAt2To32) {
  RdtSequenceTracker t;
  ASSERT_EQ(t.on_record(0xFFFFFFFDU), RdtSeqResult::kFirst);
  EXPECT_EQ(t.on_record(0xFFFFFFFFU), RdtSeqResult::kGap);  // 0xFFFFFFFE lost
  EXPECT_EQ(t.on_record(0x00000000U), RdtSeqResult::kInOrder);
  EXPECT_EQ(t.on_record(0xFFFFFFFEU), RdtSeqResult::kOutOfOrder);
  EXPECT_EQ(t.on_record(0x00000003U), RdtSeqResult::kGap);  // 1, 2 lost
  EXPECT_EQ(t.lost(), 3U);
  EXPECT_EQ(t.out_of_order(), 1U);
  EXPECT_EQ(t.restarts(), 0U);
}

TEST(RdtSequenceTracker, LargeStepIsARestartNotLoss) {
  RdtSequenceTracker t(RdtTrackerConfig{.restart_threshold = 1000, .stale_cycles = 5});
  ASSERT_EQ(t.on_record(50'000), RdtSeqResult::kFirst);
  EXPECT_EQ(t.on_record(1), RdtSeqResult::kRestart);  // streaming restarted at 1
  EXPECT_EQ(t.on_record(2), RdtSeqResult::kInOrder);
  EXPECT_EQ(t.on_record(1002), RdtSeqResult::kGap);  // exactly the threshold: still loss
  EXPECT_EQ(t.lost(), 999U);
  EXPECT_EQ(t.on_record(0x80000000U), RdtSeqResult::kRestart);  // farthest point of the circle
  EXPECT_EQ(t.restarts(), 2U);
}

TEST(RdtSequenceTracker, StreamGoesStaleAfterMissedCycles) {
  RdtSequenceTracker t(RdtTrackerConfig{.restart_threshold = 10'000, .stale_cycles = 3});
  EXPECT_TRUE(t.end_cycle());  // nothing yet
  ASSERT_EQ(t.on_record(1), RdtSeqResult::kFirst);
  EXPECT_FALSE(t.end_cycle());
  EXPECT_FALSE(t.end_cycle());                           // 1 missed
  EXPECT_EQ(t.on_record(1), RdtSeqResult::kOutOfOrder);  // a duplicate does not count as alive
  EXPECT_FALSE(t.end_cycle());                           // 2 missed
  EXPECT_TRUE(t.end_cycle());                            // 3 missed: stale
  EXPECT_EQ(t.on_record(2), RdtSeqResult::kInOrder);
  EXPECT_FALSE(t.end_cycle());  // fresh again
  t.reset();
  EXPECT_TRUE(t.stale());
  EXPECT_EQ(t.received(), 0U);
}

}  // namespace
}  // namespace dualarm::drivers
