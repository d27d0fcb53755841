// The wire codecs are real-time safe: thousands of encode / decode / sequence-tracker / CAN
// assembler / calibration-reader / to-measurement calls, on valid packets and on packets broken
// in every way the decoders check, make no heap allocation, no free and take no mutex on the
// calling thread. STYLE.md sec. 4; the interposer is tests/rt/alloc_interposer.cpp.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/ati_rdt.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>

namespace dualarm::rt_test {
namespace {

using namespace drivers;

// A deterministic generator that does not allocate (std::mt19937 would not either, but this
// keeps the tracked region free of anything but the codecs).
struct XorShift {
  std::uint64_t s = 0x9E3779B97F4A7C15ULL;
  std::uint64_t next() noexcept {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
};

void put_f32x2(CanFrame& f, float a, float b) {
  std::uint32_t u = 0, v = 0;
  std::memcpy(&u, &a, 4);
  std::memcpy(&v, &b, 4);
  for (int i = 0; i < 4; ++i) {
    f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (24 - 8 * i));
    f.data[static_cast<std::size_t>(4 + i)] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
  }
}

// What one round of the workload did, to prove the tracked region did real work.
struct Tally {
  std::uint64_t hsc_ok = 0, hsc_rejected = 0, rdt_ok = 0, rdt_rejected = 0, can_samples = 0, can_rejected = 0,
                measurements = 0, calibrations = 0;
};

using Hook = void (*)(std::uint64_t round);

// Everything a receive or send path of the cycle does with the codecs, `rounds` times.
Tally run_codecs(int rounds, Hook hook) {
  Tally t;
  XorShift rng;
  HscSequenceTracker hsc_tracker;
  RdtSequenceTracker rdt_tracker;
  AtiCanAssembler assembler;
  const std::array<double, 6> bias{1.0, -2.0, 3.0, -4.0, 5.0, -6.0};
  std::array<std::uint8_t, kHscMaxPacketSize> buf{};
  std::array<std::uint8_t, kRdtRecordSize> rdt_buf{};
  for (int k = 0; k < rounds; ++k) {
    const auto round = static_cast<std::uint32_t>(k);
    if (hook != nullptr) hook(round);

    // HSC: a command and a state, encoded, decoded intact and with one byte changed.
    HscCommand cmd;
    cmd.sequence = round;
    cmd.flags = kHscFlagMotion | (k == 0 ? kHscFlagSessionStart : 0U);
    for (std::size_t j = 0; j < cmd.dq_rad.size(); ++j) cmd.dq_rad[j] = 1e-5 * static_cast<double>(j) * (k % 3 - 1);
    if (encode_command(cmd, buf) != HscStatus::kOk) return t;
    HscCommand cmd_back;
    const std::span<const std::uint8_t> cmd_bytes(buf.data(), kHscCommandSize);
    HscMessageType type{};
    if (peek_type(cmd_bytes, type) == HscStatus::kOk && decode_command(cmd_bytes, cmd_back) == HscStatus::kOk)
      ++t.hsc_ok;
    buf[rng.next() % kHscCommandSize] ^= static_cast<std::uint8_t>(1U + rng.next() % 255U);
    if (decode_command(cmd_bytes, cmd_back) != HscStatus::kOk) ++t.hsc_rejected;
    if (decode_command(cmd_bytes.first(rng.next() % kHscCommandSize), cmd_back) != HscStatus::kOk) ++t.hsc_rejected;
    HscCommand bad = cmd;
    bad.dq_rad[round % bad.dq_rad.size()] = std::numeric_limits<double>::quiet_NaN();
    if (encode_command(bad, buf) == HscStatus::kNonFinite) ++t.hsc_rejected;

    HscState st;
    st.echoed_sequence = round;
    st.robot_sequence = round * 2U + static_cast<std::uint32_t>(rng.next() % 3U);  // gaps and duplicates
    st.status = kHscStatusServoOn | kHscStatusHscActive;
    for (std::size_t j = 0; j < st.q_rad.size(); ++j) st.q_rad[j] = 0.01 * static_cast<double>(j);
    if (encode_state(st, buf) != HscStatus::kOk) return t;
    HscState st_back;
    const std::span<const std::uint8_t> st_bytes(buf.data(), kHscStateSize);
    if (decode_state(st_bytes, st_back) == HscStatus::kOk) {
      ++t.hsc_ok;
      static_cast<void>(hsc_tracker.on_packet(st_back.robot_sequence));
    }
    if (decode_command(st_bytes, cmd_back) == HscStatus::kBadType) ++t.hsc_rejected;
    static_cast<void>(hsc_tracker.end_cycle());
    if (hsc_tracker.state() == HscLinkState::kDropped || hsc_tracker.state() == HscLinkState::kLost)
      hsc_tracker.reset();
    static_cast<void>(crc32_iso_hdlc(st_bytes));

    // RDT: a record with gaps, reordering and restarts, and datagrams of the wrong size.
    std::array<std::uint8_t, kRdtRequestSize> req{};
    static_cast<void>(encode_rdt_request(RdtCommand::kStartRealTimeStreaming, 0, req));
    for (std::size_t i = 0; i < rdt_buf.size(); ++i) rdt_buf[i] = static_cast<std::uint8_t>(rng.next());
    const std::uint32_t seq = (k % 50 == 49) ? static_cast<std::uint32_t>(rng.next())
                                             : round + static_cast<std::uint32_t>(rng.next() % 4U);
    for (int i = 0; i < 4; ++i) rdt_buf[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(seq >> (24 - 8 * i));
    RdtRecord rec;
    if (decode_rdt_record(rdt_buf, rec) == RdtStatus::kOk) {
      ++t.rdt_ok;
      static_cast<void>(rdt_tracker.on_record(rec.rdt_sequence));
      control::FtMeasurement m;
      if (rdt_to_measurement(rec, RdtScale{}, m) == RdtStatus::kOk) ++t.measurements;
      escape(&m);
      if (rdt_to_measurement(rec, RdtScale{0.0, 1.0}, m) == RdtStatus::kBadScale) ++t.rdt_rejected;
    }
    if (decode_rdt_record(std::span<const std::uint8_t>(rdt_buf).first(rng.next() % kRdtRecordSize), rec) ==
        RdtStatus::kBadLength)
      ++t.rdt_rejected;
    static_cast<void>(rdt_tracker.end_cycle());

    // ATI CAN: the calibration read every 100 rounds, then an SG poll's answers (sometimes out of
    // order, with a wrong dlc, or from another sensor), assembled and converted.
    if (k % 100 == 0) {
      AtiCanCalibrationReader reader;
      CanFrame f;
      for (std::uint8_t row = 0; row < 6; ++row) {
        static_cast<void>(encode_ati_matrix_request(kAtiCanDefaultBase, row, f));
        for (std::uint8_t part = 0; part < 3; ++part) {
          f.id = ati_can_id(kAtiCanDefaultBase, static_cast<AtiCanOpcode>(0x2 + part));
          f.dlc = 8;
          put_f32x2(f, row == 2 * part ? 1.0F : 0.01F, row == 2 * part + 1 ? 1.0F : -0.02F);
          static_cast<void>(reader.on_matrix_frame(row, f));
        }
      }
      f.dlc = 7;
      if (reader.on_matrix_frame(0, f) == AtiCanStatus::kBadDlc) ++t.can_rejected;
      f = CanFrame{ati_can_id(kAtiCanDefaultBase, AtiCanOpcode::kReadCountsPerUnit), 8, {0, 0, 0, 16, 0, 0, 1, 0}};
      static_cast<void>(reader.on_counts_frame(f));
      AtiCanCalibration cal;
      if (reader.get(cal) == AtiCanStatus::kOk) ++t.calibrations;
      std::array<char, 8> serial{};
      f = CanFrame{
          ati_can_id(kAtiCanDefaultBase, AtiCanOpcode::kReadSerial), 8, {'F', 'T', '0', '1', '2', '3', '4', '5'}};
      static_cast<void>(decode_ati_serial(f, kAtiCanDefaultBase, serial));
      AtiFirmwareVersion fw;
      if (decode_ati_firmware(f, kAtiCanDefaultBase, fw) == AtiCanStatus::kWrongId) ++t.can_rejected;
      escape(&cal);
    }
    CanFrame request;
    static_cast<void>(encode_ati_request(kAtiCanDefaultBase, AtiCanOpcode::kReadSg, request));
    static_cast<void>(assembler.on_frame(request));
    CanFrame first{ati_can_id(kAtiCanDefaultBase, AtiCanOpcode::kReadSg), 8, {}};
    CanFrame second{ati_can_id(kAtiCanDefaultBase, AtiCanOpcode::kReadSgSecond), 6, {}};
    for (std::size_t i = 2; i < 8; ++i) first.data[i] = static_cast<std::uint8_t>(rng.next());
    for (std::size_t i = 0; i < 6; ++i) second.data[i] = static_cast<std::uint8_t>(rng.next());
    const std::uint64_t mode = rng.next() % 8U;
    if (mode == 0) second.dlc = 5;                                             // wrong dlc
    if (mode == 1) second.id = ati_can_id(0x21, AtiCanOpcode::kReadSgSecond);  // another sensor
    if (mode != 2) static_cast<void>(assembler.on_frame(first));               // mode 2: an orphan
    if (assembler.on_frame(second) == AtiAssembleResult::kSample) {
      ++t.can_samples;
      AtiCanCalibration cal;
      cal.M.setIdentity();
      cal.counts_per_force = 16.0;
      cal.counts_per_torque = 256.0;
      control::FtMeasurement m;
      if (ati_can_to_measurement(cal, assembler.sample(), bias, m) == AtiCanStatus::kOk) ++t.measurements;
      escape(&m);
      cal.counts_per_force = 0.0;
      if (ati_can_to_measurement(cal, assembler.sample(), bias, m) == AtiCanStatus::kBadCounts) ++t.can_rejected;
    } else {
      ++t.can_rejected;
    }
  }
  escape(&hsc_tracker);
  escape(&rdt_tracker);
  return t;
}

constexpr int kRounds = 5000;

void expect_did_work(const Tally& t, int rounds) {
  const auto n = static_cast<std::uint64_t>(rounds);
  EXPECT_EQ(t.hsc_ok, 2 * n);
  EXPECT_EQ(t.hsc_rejected, 4 * n);  // a changed byte, a short datagram, a NaN, a state as command
  EXPECT_EQ(t.rdt_ok, n);
  EXPECT_EQ(t.rdt_rejected, 2 * n);
  EXPECT_EQ(t.calibrations, (n + 99) / 100);
  EXPECT_GT(t.can_samples, n / 2);
  EXPECT_GT(t.can_rejected, n / 8);
  EXPECT_EQ(t.measurements, t.rdt_ok + t.can_samples);
}

TEST(ZeroAllocCodecs, EncodeDecodeTrackAssembleConvert) {
  const Tally warm = run_codecs(200, nullptr);  // first touches of every code path
  expect_did_work(warm, 200);
  reset_first_event();
  Tally t;
  AllocationCounts c;
  {
    ScopedAllocationTracking tracking;
    t = run_codecs(kRounds, nullptr);
    c = tracking.stop();
  }
  EXPECT_TRUE(c.clean()) << "the codecs: " << counts_text(c);
  if (!c.clean()) print_first_event(stderr);
  expect_did_work(t, kRounds);
}

// The harness sees what runs inside the workload: a hook that allocates and takes a mutex every
// 500 rounds, called from inside run_codecs(), is counted exactly.
std::mutex g_hook_mutex;
void allocating_hook(std::uint64_t round) {
  if (round % 500 != 0) return;
  const std::lock_guard<std::mutex> guard(g_hook_mutex);
  auto* p = new std::array<double, 32>{};
  escape(p);
  delete p;
}

TEST(ZeroAllocCodecs, HarnessCountsAnAllocationInsideTheWorkload) {
  static_cast<void>(run_codecs(200, nullptr));
  AllocationCounts c;
  {
    ScopedAllocationTracking tracking;
    const Tally t = run_codecs(kRounds, &allocating_hook);
    c = tracking.stop();
    expect_did_work(t, kRounds);
  }
  EXPECT_EQ(c.new_calls, static_cast<std::uint64_t>(kRounds / 500)) << counts_text(c);
  EXPECT_EQ(c.delete_calls, static_cast<std::uint64_t>(kRounds / 500)) << counts_text(c);
  EXPECT_EQ(c.mutex_locks, static_cast<std::uint64_t>(kRounds / 500)) << counts_text(c);
  EXPECT_FALSE(c.clean());
}

}  // namespace
}  // namespace dualarm::rt_test
