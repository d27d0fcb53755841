// ATI NETCANOEM over CAN (drivers/ati_can.hpp): the input is a base id, a request to encode, a
// gauge bias and then a stream of 12-byte records [id_hi id_lo dlc aux data0..data7], each one CAN
// frame (any 16-bit id, any dlc byte) fed to every decoder, the calibration reader (row = aux % 8)
// and the sample assembler.
//  - the request encoders accept exactly the documented bases, opcodes and rows;
//  - decode_ati_serial / decode_ati_firmware accept exactly the right id and dlc, and return the
//    payload bytes;
//  - AtiCanCalibrationReader: every result, complete() and the calibration equal a reference
//    model; get() before completion refuses and leaves its output alone;
//  - AtiCanAssembler: every result and counter equal a reference model of docs/protocols.md
//    (request frame ignored, orphans, restarts, bad dlc drops the pending half); a sample carries
//    the gauges of its two frames in sg0..sg5 order (wire order 0 2 4 | 1 3 5) and the right
//    saturation mask; samples + orphans + restarts + bad + first halves + ignored == frames;
//  - ati_can_to_measurement of each sample is finite and equals M (sg - bias) ./ counts computed
//    here with plain loops (relative 1e-12), in [T; F] order.
#include "fuzz_target.hpp"

#include <dualarm/drivers/ati_can.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace {

using namespace dualarm::drivers;

std::int16_t be_i16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((p[0] << 8) | p[1]));
}
std::uint32_t be32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | p[i];
  return v;
}
float be_f32(const std::uint8_t* p) {
  const std::uint32_t bits = be32(p);
  float v = 0.0F;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

void check_requests(dualarm::fuzz::ByteReader& r) {
  const std::uint8_t base = r.u8();
  const std::uint8_t opcode = r.u8() & 0x0FU;
  const std::uint8_t row = r.u8();
  CanFrame f;
  const AtiCanStatus s = encode_ati_request(base, static_cast<AtiCanOpcode>(opcode), f);
  const bool no_data = opcode == 0x0 || opcode == 0x5 || opcode == 0x7 || opcode == 0x8 || opcode == 0xF;
  if (base > kAtiCanMaxBase) {
    FUZZ_CHECK(s == AtiCanStatus::kBadBaseId);
  } else if (!no_data) {
    FUZZ_CHECK(s == AtiCanStatus::kBadArgument);
  } else {
    FUZZ_CHECK(s == AtiCanStatus::kOk);
    FUZZ_CHECK(f.id == ((static_cast<std::uint32_t>(base) << 4) | opcode) && f.dlc == 0);
    FUZZ_CHECK(f.id <= 0x7FFU);
  }
  CanFrame m;
  const AtiCanStatus sm = encode_ati_matrix_request(base, row, m);
  if (base > kAtiCanMaxBase) {
    FUZZ_CHECK(sm == AtiCanStatus::kBadBaseId);
  } else if (row > 5) {
    FUZZ_CHECK(sm == AtiCanStatus::kBadArgument);
  } else {
    FUZZ_CHECK(sm == AtiCanStatus::kOk);
    FUZZ_CHECK(m.id == ((static_cast<std::uint32_t>(base) << 4) | 0x2U) && m.dlc == 1 && m.data[0] == row);
  }
}

struct CalibrationModel {
  std::array<std::array<double, 6>, 6> M{};
  std::uint32_t parts = 0;
  bool have_counts = false;
  double cpf = 0.0, cpt = 0.0;

  AtiCanStatus on_matrix(std::uint32_t base_id, std::uint8_t row, const CanFrame& f) {
    if (row > 5) return AtiCanStatus::kBadArgument;
    if (f.id < base_id + 2 || f.id > base_id + 4) return AtiCanStatus::kWrongId;
    if (f.dlc != 8) return AtiCanStatus::kBadDlc;
    const float a = be_f32(f.data.data()), b = be_f32(f.data.data() + 4);
    if (!std::isfinite(a) || !std::isfinite(b)) return AtiCanStatus::kNonFinite;
    const std::uint32_t part = f.id - base_id - 2;
    M[row][2 * part] = static_cast<double>(a);
    M[row][2 * part + 1] = static_cast<double>(b);
    parts |= 1U << (3 * row + part);
    return AtiCanStatus::kOk;
  }
  AtiCanStatus on_counts(std::uint32_t base_id, const CanFrame& f) {
    if (f.id != base_id + 7) return AtiCanStatus::kWrongId;
    if (f.dlc != 8) return AtiCanStatus::kBadDlc;
    const std::uint32_t a = be32(f.data.data()), b = be32(f.data.data() + 4);
    if (a == 0 || b == 0) return AtiCanStatus::kBadCounts;
    cpf = a;
    cpt = b;
    have_counts = true;
    return AtiCanStatus::kOk;
  }
  bool complete() const { return have_counts && parts == (1U << 18) - 1U; }
};

struct AssemblerModel {
  bool pending = false;
  std::uint16_t status = 0;
  std::array<std::int16_t, 3> even{};  // sg0, sg2, sg4 of the pending first half
  std::uint64_t samples = 0, orphans = 0, restarts = 0, bad = 0, first_halves = 0, ignored = 0;

  AtiAssembleResult on_frame(std::uint32_t base_id, const CanFrame& f) {
    const bool first = f.id == base_id, second = f.id == base_id + 1;
    if ((!first && !second) || (first && f.dlc == 0)) {
      ++ignored;
      return AtiAssembleResult::kIgnored;
    }
    if (first) {
      if (f.dlc != 8) {
        ++bad;
        pending = false;
        return AtiAssembleResult::kBadDlc;
      }
      const bool restarted = pending;
      status = static_cast<std::uint16_t>((f.data[0] << 8) | f.data[1]);
      for (std::size_t k = 0; k < 3; ++k) even[k] = be_i16(f.data.data() + 2 + 2 * k);
      pending = true;
      if (restarted) {
        ++restarts;
        return AtiAssembleResult::kRestarted;
      }
      ++first_halves;
      return AtiAssembleResult::kFirstHalf;
    }
    if (f.dlc != 6) {
      ++bad;
      pending = false;
      return AtiAssembleResult::kBadDlc;
    }
    if (!pending) {
      ++orphans;
      return AtiAssembleResult::kOrphan;
    }
    pending = false;
    ++samples;
    return AtiAssembleResult::kSample;
  }
};

void check_measurement(const AtiCanCalibration& cal, const AtiCanSample& sample, const std::array<double, 6>& bias) {
  dualarm::control::FtMeasurement m;
  m.sequence = 12345;
  const AtiCanStatus s = ati_can_to_measurement(cal, sample, bias, m);
  if (!(cal.counts_per_force > 0.0) || !(cal.counts_per_torque > 0.0)) {
    FUZZ_CHECK(s == AtiCanStatus::kBadCounts);
    return;
  }
  FUZZ_CHECK(s == AtiCanStatus::kOk);
  FUZZ_CHECK(m.sequence == 12345);  // left to the caller
  FUZZ_CHECK(m.saturated == sample.saturated());
  for (int i = 0; i < 6; ++i) {
    double ref = 0.0, magnitude = 0.0;
    for (int j = 0; j < 6; ++j) {
      const double term = cal.M(i, j) * (static_cast<double>(sample.gauges[static_cast<std::size_t>(j)]) -
                                         bias[static_cast<std::size_t>(j)]);
      ref += term;
      magnitude += std::abs(term);
    }
    const double scale = i < 3 ? cal.counts_per_force : cal.counts_per_torque;
    ref /= scale;
    magnitude /= scale;
    const double got = i < 3 ? m.wrench_S[3 + i] : m.wrench_S[i - 3];  // wrench_S = [T; F]
    FUZZ_CHECK(std::isfinite(got));
    FUZZ_CHECK(std::abs(got - ref) <= 1e-12 * magnitude + std::numeric_limits<double>::denorm_min());
  }
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_ati_can) {
  dualarm::fuzz::ByteReader r(data, size);
  const std::uint8_t base = r.u8() & kAtiCanMaxBase;
  const std::uint32_t base_id = static_cast<std::uint32_t>(base) << 4;
  check_requests(r);
  // A host-side gauge bias inside the gauge range (what averaging samples gives).
  std::array<double, 6> bias{};
  if ((r.u8() & 1U) != 0)
    for (double& b : bias) b = static_cast<double>(static_cast<std::int16_t>(r.u16())) + r.u8() / 256.0;

  AtiCanCalibrationReader reader(base);
  CalibrationModel cal_model;
  AtiCanAssembler assembler(base);
  AssemblerModel asm_model;
  // Before the reader completes, samples are converted with a fixed, plausible calibration.
  AtiCanCalibration fixed;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) fixed.M(i, j) = (i == j ? 1.0 : 0.01 * (i - j));
  fixed.counts_per_force = 16.0;
  fixed.counts_per_torque = 256.0;
  std::uint64_t frames = 0;

  while (r.remaining() >= 4) {
    CanFrame f;
    f.id = r.u16();
    f.dlc = r.u8();
    const std::uint8_t aux = r.u8();
    for (std::uint8_t& b : f.data) b = r.u8();
    ++frames;

    std::array<char, 8> serial{};
    const AtiCanStatus ss = decode_ati_serial(f, base, serial);
    if (f.id != base_id + 5) FUZZ_CHECK(ss == AtiCanStatus::kWrongId);
    else if (f.dlc != 8) FUZZ_CHECK(ss == AtiCanStatus::kBadDlc);
    else FUZZ_CHECK(ss == AtiCanStatus::kOk && std::memcmp(serial.data(), f.data.data(), 8) == 0);

    AtiFirmwareVersion fw{1, 2, 3};
    const AtiCanStatus sf = decode_ati_firmware(f, base, fw);
    if (f.id != base_id + 15) FUZZ_CHECK(sf == AtiCanStatus::kWrongId);
    else if (f.dlc != 4) FUZZ_CHECK(sf == AtiCanStatus::kBadDlc);
    else
      FUZZ_CHECK(sf == AtiCanStatus::kOk && fw.major == f.data[0] && fw.minor == f.data[1] &&
                 fw.build == ((f.data[2] << 8) | f.data[3]));
    if (sf != AtiCanStatus::kOk) FUZZ_CHECK(fw.major == 1 && fw.minor == 2 && fw.build == 3);  // untouched

    const std::uint8_t row = aux % 8U;
    FUZZ_CHECK(reader.on_matrix_frame(row, f) == cal_model.on_matrix(base_id, row, f));
    FUZZ_CHECK(reader.on_counts_frame(f) == cal_model.on_counts(base_id, f));
    FUZZ_CHECK(reader.complete() == cal_model.complete());
    AtiCanCalibration cal;
    cal.counts_per_force = -1.0;
    const AtiCanStatus sg = reader.get(cal);
    if (!cal_model.complete()) {
      FUZZ_CHECK(sg == AtiCanStatus::kIncomplete && cal.counts_per_force == -1.0);
    } else {
      FUZZ_CHECK(sg == AtiCanStatus::kOk);
      FUZZ_CHECK(cal.counts_per_force == cal_model.cpf && cal.counts_per_torque == cal_model.cpt);
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
          FUZZ_CHECK(cal.M(i, j) == cal_model.M[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
    }

    const std::array<std::int16_t, 3> even = asm_model.even;
    const AtiAssembleResult expected = asm_model.on_frame(base_id, f);
    const AtiAssembleResult got = assembler.on_frame(f);
    FUZZ_CHECK(got == expected);
    FUZZ_CHECK(assembler.samples() == asm_model.samples && assembler.orphans() == asm_model.orphans &&
               assembler.restarts() == asm_model.restarts && assembler.bad_frames() == asm_model.bad);
    FUZZ_CHECK(asm_model.samples + asm_model.orphans + asm_model.restarts + asm_model.bad + asm_model.first_halves +
                   asm_model.ignored ==
               frames);
    if (got == AtiAssembleResult::kSample) {
      const AtiCanSample& s = assembler.sample();
      FUZZ_CHECK(s.status == asm_model.status);
      for (std::size_t k = 0; k < 3; ++k) {
        FUZZ_CHECK(s.gauges[2 * k] == even[k]);                            // first frame: sg0, sg2, sg4
        FUZZ_CHECK(s.gauges[2 * k + 1] == be_i16(f.data.data() + 2 * k));  // second: sg1, sg3, sg5
      }
      std::uint8_t mask = 0;
      for (std::size_t k = 0; k < 6; ++k)
        if (s.gauges[k] == 32767 || s.gauges[k] == -32768) mask = static_cast<std::uint8_t>(mask | (1U << k));
      FUZZ_CHECK(s.saturated_mask == mask);
      check_measurement(sg == AtiCanStatus::kOk ? cal : fixed, s, bias);
      AtiCanCalibration no_counts = fixed;
      no_counts.counts_per_torque = 0.0;
      check_measurement(no_counts, s, bias);
    }
  }
}
