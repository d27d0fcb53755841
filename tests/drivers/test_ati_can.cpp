// ATI F/T over CAN (NETCANOEM). Frames written by hand from the protocol description; the
// calibration example is computed by hand in the comments.
#include <dualarm/drivers/ati_can.hpp>

#include <gtest/gtest.h>

#include <limits>

#include <array>
#include <cstdint>

namespace dualarm::drivers {
namespace {

using Data = std::array<std::uint8_t, 8>;

CanFrame frame(std::uint32_t id, std::uint8_t dlc, Data data) { return CanFrame{id, dlc, data}; }

TEST(AtiCan, IdsAndRequestsAreByteExact) {
  EXPECT_EQ(ati_can_id(0x20, AtiCanOpcode::kReadSg), 0x200U);
  EXPECT_EQ(ati_can_id(0x7F, AtiCanOpcode::kReadFirmware), 0x7FFU);  // largest 11-bit id
  CanFrame f;
  ASSERT_EQ(encode_ati_request(0x20, AtiCanOpcode::kReadSg, f), AtiCanStatus::kOk);
  EXPECT_EQ(f.id, 0x200U);
  EXPECT_EQ(f.dlc, 0);
  ASSERT_EQ(encode_ati_request(0x20, AtiCanOpcode::kReadCountsPerUnit, f), AtiCanStatus::kOk);
  EXPECT_EQ(f.id, 0x207U);
  ASSERT_EQ(encode_ati_request(0x21, AtiCanOpcode::kReadSerial, f), AtiCanStatus::kOk);
  EXPECT_EQ(f.id, 0x215U);
  ASSERT_EQ(encode_ati_request(0x20, AtiCanOpcode::kReadFirmware, f), AtiCanStatus::kOk);
  EXPECT_EQ(f.id, 0x20FU);
  ASSERT_EQ(encode_ati_matrix_request(0x20, 3, f), AtiCanStatus::kOk);
  EXPECT_EQ(f.id, 0x202U);
  EXPECT_EQ(f.dlc, 1);
  EXPECT_EQ(f.data[0], 3);
  EXPECT_EQ(encode_ati_matrix_request(0x20, 6, f), AtiCanStatus::kBadArgument);
  EXPECT_EQ(encode_ati_request(0x80, AtiCanOpcode::kReadSg, f), AtiCanStatus::kBadBaseId);
  EXPECT_EQ(encode_ati_matrix_request(0x80, 0, f), AtiCanStatus::kBadBaseId);
  EXPECT_EQ(encode_ati_request(0x20, AtiCanOpcode::kReadMatrix, f), AtiCanStatus::kBadArgument);
  EXPECT_EQ(encode_ati_request(0x20, AtiCanOpcode::kSetActiveCalibration, f), AtiCanStatus::kBadArgument);
}

TEST(AtiCan, SerialAndFirmware) {
  std::array<char, 8> serial{};
  ASSERT_EQ(decode_ati_serial(frame(0x205, 8, {'F', 'T', '1', '2', '3', '4', '5', 0}), 0x20, serial),
            AtiCanStatus::kOk);
  EXPECT_EQ(serial, (std::array<char, 8>{'F', 'T', '1', '2', '3', '4', '5', 0}));
  EXPECT_EQ(decode_ati_serial(frame(0x215, 8, {}), 0x20, serial), AtiCanStatus::kWrongId);
  EXPECT_EQ(decode_ati_serial(frame(0x205, 7, {}), 0x20, serial), AtiCanStatus::kBadDlc);
  AtiFirmwareVersion v;
  ASSERT_EQ(decode_ati_firmware(frame(0x20F, 4, {0x02, 0x05, 0x01, 0x2C}), 0x20, v), AtiCanStatus::kOk);
  EXPECT_EQ(v.major, 2);
  EXPECT_EQ(v.minor, 5);
  EXPECT_EQ(v.build, 300);
  EXPECT_EQ(decode_ati_firmware(frame(0x20E, 4, {}), 0x20, v), AtiCanStatus::kWrongId);
  EXPECT_EQ(decode_ati_firmware(frame(0x20F, 8, {}), 0x20, v), AtiCanStatus::kBadDlc);
}

// The hand example. Matrix (rows Fx..Tz, columns sg0..sg5), all exact in float:
//   Fx: [ 1  -1   0    0  0   0.5 ]
//   Fy: [ 0   2   0    0  0   0   ]
//   Fz: [ 0   0  -1    0  0   0   ]
//   Tx: [ 0   0   0 0.25  0   0   ]
//   Ty: [ 0   0   0    0  4   0   ]
//   Tz: [ 0   0   0    0  0   1   ]
// CPF = 100 counts/N, CPT = 1000 counts/(N m).
// SG answer: status 0, sg0 = 1000, sg2 = -300, sg4 = 50 | sg1 = 200, sg3 = 400, sg5 = -32768.
// Bias sg0 = 100, others 0  ->  sg - bias = [900, 200, -300, 400, 50, -32768].
//   Fx = (900 - 200 + 0.5 * -32768) / 100 = (700 - 16384) / 100 = -156.84 N
//   Fy = 2 * 200 / 100 = 4 N;  Fz = 300 / 100 = 3 N
//   Tx = 0.25 * 400 / 1000 = 0.1;  Ty = 4 * 50 / 1000 = 0.2;  Tz = -32768 / 1000 = -32.768 N m
struct RowFrames {
  Data c01, c23, c45;
};
const std::array<RowFrames, 6> kRows{{
    {{0x3F, 0x80, 0x00, 0x00, 0xBF, 0x80, 0x00, 0x00}, {}, {0x00, 0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x00}},
    {{0x00, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00}, {}, {}},
    {{}, {0xBF, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}, {}},
    {{}, {0x00, 0x00, 0x00, 0x00, 0x3E, 0x80, 0x00, 0x00}, {}},
    {{}, {}, {0x40, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}},
    {{}, {}, {0x00, 0x00, 0x00, 0x00, 0x3F, 0x80, 0x00, 0x00}},
}};
const CanFrame kCounts = frame(0x207, 8, {0x00, 0x00, 0x00, 0x64, 0x00, 0x00, 0x03, 0xE8});
const CanFrame kSgFirst = frame(0x200, 8, {0x00, 0x00, 0x03, 0xE8, 0xFE, 0xD4, 0x00, 0x32});
const CanFrame kSgSecond = frame(0x201, 6, {0x00, 0xC8, 0x01, 0x90, 0x80, 0x00, 0x00, 0x00});

AtiCanCalibration read_example_calibration() {
  AtiCanCalibrationReader reader(0x20);
  for (std::uint8_t r = 0; r < 6; ++r) {
    EXPECT_FALSE(reader.complete());
    EXPECT_EQ(reader.on_matrix_frame(r, frame(0x202, 8, kRows[r].c01)), AtiCanStatus::kOk);
    EXPECT_EQ(reader.on_matrix_frame(r, frame(0x203, 8, kRows[r].c23)), AtiCanStatus::kOk);
    EXPECT_EQ(reader.on_matrix_frame(r, frame(0x204, 8, kRows[r].c45)), AtiCanStatus::kOk);
  }
  AtiCanCalibration cal;
  EXPECT_EQ(reader.get(cal), AtiCanStatus::kIncomplete);  // counts per unit still missing
  EXPECT_EQ(reader.on_counts_frame(kCounts), AtiCanStatus::kOk);
  EXPECT_TRUE(reader.complete());
  EXPECT_EQ(reader.get(cal), AtiCanStatus::kOk);
  return cal;
}

TEST(AtiCan, ReadsTheCalibrationMatrixAndCounts) {
  const AtiCanCalibration cal = read_example_calibration();
  Eigen::Matrix<double, 6, 6> expected = Eigen::Matrix<double, 6, 6>::Zero();
  expected(0, 0) = 1.0;
  expected(0, 1) = -1.0;
  expected(0, 5) = 0.5;
  expected(1, 1) = 2.0;
  expected(2, 2) = -1.0;
  expected(3, 3) = 0.25;
  expected(4, 4) = 4.0;
  expected(5, 5) = 1.0;
  EXPECT_EQ(cal.M, expected);
  EXPECT_EQ(cal.counts_per_force, 100.0);
  EXPECT_EQ(cal.counts_per_torque, 1000.0);
}

TEST(AtiCan, CalibrationReaderRejectsBadFrames) {
  AtiCanCalibrationReader reader(0x20);
  EXPECT_EQ(reader.on_matrix_frame(6, frame(0x202, 8, {})), AtiCanStatus::kBadArgument);
  EXPECT_EQ(reader.on_matrix_frame(0, frame(0x205, 8, {})), AtiCanStatus::kWrongId);
  EXPECT_EQ(reader.on_matrix_frame(0, frame(0x212, 8, {})), AtiCanStatus::kWrongId);  // other sensor
  EXPECT_EQ(reader.on_matrix_frame(0, frame(0x202, 4, {})), AtiCanStatus::kBadDlc);
  EXPECT_EQ(reader.on_matrix_frame(0, frame(0x202, 8, {0x7F, 0xC0, 0x00, 0x00, 0, 0, 0, 0})),  // NaN
            AtiCanStatus::kNonFinite);
  EXPECT_EQ(reader.on_matrix_frame(0, frame(0x203, 8, {0, 0, 0, 0, 0x7F, 0x80, 0x00, 0x00})),  // +Inf
            AtiCanStatus::kNonFinite);
  EXPECT_EQ(reader.on_counts_frame(frame(0x207, 8, {0, 0, 0, 0, 0, 0, 0x03, 0xE8})), AtiCanStatus::kBadCounts);
  EXPECT_EQ(reader.on_counts_frame(frame(0x207, 6, {})), AtiCanStatus::kBadDlc);
  EXPECT_EQ(reader.on_counts_frame(frame(0x206, 8, {})), AtiCanStatus::kWrongId);
  EXPECT_FALSE(reader.complete());
}

TEST(AtiCan, AssemblesAndReordersGauges) {
  AtiCanAssembler a(0x20);
  EXPECT_EQ(a.on_frame(kSgFirst), AtiAssembleResult::kFirstHalf);
  EXPECT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kSample);
  const AtiCanSample& s = a.sample();
  EXPECT_EQ(s.status, 0);
  EXPECT_EQ(s.gauges, (std::array<std::int16_t, 6>{1000, 200, -300, 400, 50, -32768}));
  EXPECT_EQ(s.saturated_mask, 1U << 5);
  EXPECT_TRUE(s.saturated());
  EXPECT_EQ(a.samples(), 1U);
}

TEST(AtiCan, AppliesTheCalibrationAsComputedByHand) {
  const AtiCanCalibration cal = read_example_calibration();
  AtiCanAssembler a(0x20);
  ASSERT_EQ(a.on_frame(kSgFirst), AtiAssembleResult::kFirstHalf);
  ASSERT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kSample);
  control::FtMeasurement m;
  ASSERT_EQ(ati_can_to_measurement(cal, a.sample(), {100.0, 0.0, 0.0, 0.0, 0.0, 0.0}, m), AtiCanStatus::kOk);
  constexpr double kTol = 1e-12;
  EXPECT_NEAR(m.wrench_S[0], 0.1, kTol);      // Tx
  EXPECT_NEAR(m.wrench_S[1], 0.2, kTol);      // Ty
  EXPECT_NEAR(m.wrench_S[2], -32.768, kTol);  // Tz
  EXPECT_NEAR(m.wrench_S[3], -156.84, kTol);  // Fx
  EXPECT_NEAR(m.wrench_S[4], 4.0, kTol);      // Fy
  EXPECT_NEAR(m.wrench_S[5], 3.0, kTol);      // Fz
  EXPECT_TRUE(m.saturated);

  control::FtMeasurement untouched;
  EXPECT_EQ(ati_can_to_measurement(AtiCanCalibration{}, a.sample(), {}, untouched), AtiCanStatus::kBadCounts);
  EXPECT_EQ(untouched.wrench_S.norm(), 0.0);
  // A non-finite bias (only the API can give one) never becomes a wrench.
  EXPECT_EQ(ati_can_to_measurement(cal, a.sample(), {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0, 0.0, 0.0},
                                   untouched),
            AtiCanStatus::kNonFinite);
  EXPECT_EQ(ati_can_to_measurement(cal, a.sample(), {0.0, std::numeric_limits<double>::infinity(), 0.0, 0.0, 0.0, 0.0},
                                   untouched),
            AtiCanStatus::kNonFinite);
  EXPECT_EQ(untouched.wrench_S.norm(), 0.0);
}

TEST(AtiCan, SaturationAtBothLimits) {
  AtiCanAssembler a(0x20);
  ASSERT_EQ(a.on_frame(frame(0x200, 8, {0x00, 0x00, 0x7F, 0xFF, 0x80, 0x00, 0x7F, 0xFE})),
            AtiAssembleResult::kFirstHalf);
  ASSERT_EQ(a.on_frame(frame(0x201, 6, {0x80, 0x01, 0x00, 0x00, 0x7F, 0xFF, 0, 0})), AtiAssembleResult::kSample);
  // sg0 = +32767, sg2 = -32768 saturated; sg4 = 32766, sg1 = -32767 not; sg5 = +32767 saturated.
  EXPECT_EQ(a.sample().gauges, (std::array<std::int16_t, 6>{32767, -32767, -32768, 0, 32766, 32767}));
  EXPECT_EQ(a.sample().saturated_mask, (1U << 0) | (1U << 2) | (1U << 5));
  ASSERT_EQ(a.on_frame(frame(0x200, 8, {0x00, 0x00, 0x7F, 0xFE, 0x80, 0x01, 0x00, 0x00})),
            AtiAssembleResult::kFirstHalf);
  ASSERT_EQ(a.on_frame(frame(0x201, 6, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0, 0})), AtiAssembleResult::kSample);
  EXPECT_FALSE(a.sample().saturated());
}

TEST(AtiCan, AssemblerOrdering) {
  AtiCanAssembler a(0x20);
  // A second half first is an orphan and dropped.
  EXPECT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kOrphan);
  // Frames of another sensor and our own request on the bus are ignored.
  EXPECT_EQ(a.on_frame(frame(0x210, 8, {})), AtiAssembleResult::kIgnored);
  EXPECT_EQ(a.on_frame(frame(0x200, 0, {})), AtiAssembleResult::kIgnored);
  EXPECT_EQ(a.on_frame(kCounts), AtiAssembleResult::kIgnored);
  // Two first halves: the older is dropped; the pair completes with the newer.
  EXPECT_EQ(a.on_frame(frame(0x200, 8, {0x00, 0x00, 0x00, 0x01, 0x00, 0x01, 0x00, 0x01})),
            AtiAssembleResult::kFirstHalf);
  EXPECT_EQ(a.on_frame(kSgFirst), AtiAssembleResult::kRestarted);
  EXPECT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kSample);
  EXPECT_EQ(a.sample().gauges[0], 1000);
  // A second half cannot be used twice.
  EXPECT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kOrphan);
  // A bad-length half drops the pending one.
  EXPECT_EQ(a.on_frame(kSgFirst), AtiAssembleResult::kFirstHalf);
  EXPECT_EQ(a.on_frame(frame(0x201, 8, {})), AtiAssembleResult::kBadDlc);
  EXPECT_EQ(a.on_frame(kSgSecond), AtiAssembleResult::kOrphan);
  EXPECT_EQ(a.on_frame(frame(0x200, 7, {})), AtiAssembleResult::kBadDlc);
  EXPECT_EQ(a.samples(), 1U);
  EXPECT_EQ(a.orphans(), 3U);
  EXPECT_EQ(a.restarts(), 1U);
  EXPECT_EQ(a.bad_frames(), 2U);
}

TEST(AtiCan, StatusBits) {
  const AtiCanStatusBits ok = decode_ati_can_status(0);
  EXPECT_FALSE(ok.any_error || ok.watchdog_reset || ok.supply_out_of_range || ok.bad_calibration || ok.hardware_fault ||
               ok.temperature_out_of_range || ok.can_bus_error);
  EXPECT_TRUE(decode_ati_can_status(0x8000).any_error);
  EXPECT_TRUE(decode_ati_can_status(0x0001).watchdog_reset);
  EXPECT_TRUE(decode_ati_can_status(0x0010).supply_out_of_range);
  EXPECT_TRUE(decode_ati_can_status(0x0020).supply_out_of_range);
  EXPECT_TRUE(decode_ati_can_status(0x0040).bad_calibration);
  EXPECT_TRUE(decode_ati_can_status(0x0100).bad_calibration);
  EXPECT_TRUE(decode_ati_can_status(0x0002).hardware_fault);
  EXPECT_TRUE(decode_ati_can_status(0x0080).hardware_fault);
  EXPECT_TRUE(decode_ati_can_status(0x0800).temperature_out_of_range);
  EXPECT_TRUE(decode_ati_can_status(0x1000).temperature_out_of_range);
  EXPECT_TRUE(decode_ati_can_status(0x4000).can_bus_error);
  // The status travels in the first SG frame.
  AtiCanAssembler a(0x20);
  ASSERT_EQ(a.on_frame(frame(0x200, 8, {0x80, 0x40, 0, 0, 0, 0, 0, 0})), AtiAssembleResult::kFirstHalf);
  ASSERT_EQ(a.on_frame(frame(0x201, 6, {})), AtiAssembleResult::kSample);
  EXPECT_EQ(a.sample().status, 0x8040);
  EXPECT_TRUE(decode_ati_can_status(a.sample().status).any_error);
  EXPECT_TRUE(decode_ati_can_status(a.sample().status).bad_calibration);
}

}  // namespace
}  // namespace dualarm::drivers
