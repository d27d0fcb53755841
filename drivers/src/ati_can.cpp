#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/detail/bytes.hpp>

#include <cmath>

namespace dualarm::drivers {

using namespace detail;

namespace {
bool is(const CanFrame& f, std::uint8_t base, AtiCanOpcode op) noexcept { return f.id == ati_can_id(base, op); }
}  // namespace

AtiCanStatus encode_ati_request(std::uint8_t base, AtiCanOpcode opcode, CanFrame& out) noexcept {
  if (base > kAtiCanMaxBase) return AtiCanStatus::kBadBaseId;
  switch (opcode) {
    case AtiCanOpcode::kReadSg:
    case AtiCanOpcode::kReadSerial:
    case AtiCanOpcode::kReadCountsPerUnit:
    case AtiCanOpcode::kReadUnitCodes:
    case AtiCanOpcode::kReadFirmware: break;
    default: return AtiCanStatus::kBadArgument;
  }
  out = CanFrame{ati_can_id(base, opcode), 0, {}};
  return AtiCanStatus::kOk;
}

AtiCanStatus encode_ati_matrix_request(std::uint8_t base, std::uint8_t row, CanFrame& out) noexcept {
  if (base > kAtiCanMaxBase) return AtiCanStatus::kBadBaseId;
  if (row > 5) return AtiCanStatus::kBadArgument;
  out = CanFrame{ati_can_id(base, AtiCanOpcode::kReadMatrix), 1, {row, 0, 0, 0, 0, 0, 0, 0}};
  return AtiCanStatus::kOk;
}

AtiCanStatus decode_ati_serial(const CanFrame& f, std::uint8_t base, std::array<char, 8>& out) noexcept {
  if (!is(f, base, AtiCanOpcode::kReadSerial)) return AtiCanStatus::kWrongId;
  if (f.dlc != 8) return AtiCanStatus::kBadDlc;
  for (std::size_t i = 0; i < 8; ++i) out[i] = static_cast<char>(f.data[i]);
  return AtiCanStatus::kOk;
}

AtiCanStatus decode_ati_firmware(const CanFrame& f, std::uint8_t base, AtiFirmwareVersion& out) noexcept {
  if (!is(f, base, AtiCanOpcode::kReadFirmware)) return AtiCanStatus::kWrongId;
  if (f.dlc != 4) return AtiCanStatus::kBadDlc;
  out = {f.data[0], f.data[1], load_be16(f.data.data() + 2)};
  return AtiCanStatus::kOk;
}

AtiCanStatus AtiCanCalibrationReader::on_matrix_frame(std::uint8_t row, const CanFrame& f) noexcept {
  if (row > 5) return AtiCanStatus::kBadArgument;
  int part = -1;
  if (is(f, base_, AtiCanOpcode::kReadMatrix)) part = 0;
  if (is(f, base_, AtiCanOpcode::kMatrixColumns23)) part = 1;
  if (is(f, base_, AtiCanOpcode::kMatrixColumns45)) part = 2;
  if (part < 0) return AtiCanStatus::kWrongId;
  if (f.dlc != 8) return AtiCanStatus::kBadDlc;
  const float a = load_be_f32(f.data.data());
  const float b = load_be_f32(f.data.data() + 4);
  if (!std::isfinite(a) || !std::isfinite(b)) return AtiCanStatus::kNonFinite;
  cal_.M(row, 2 * part) = static_cast<double>(a);
  cal_.M(row, 2 * part + 1) = static_cast<double>(b);
  parts_ |= 1U << (3 * row + part);
  return AtiCanStatus::kOk;
}

AtiCanStatus AtiCanCalibrationReader::on_counts_frame(const CanFrame& f) noexcept {
  if (!is(f, base_, AtiCanOpcode::kReadCountsPerUnit)) return AtiCanStatus::kWrongId;
  if (f.dlc != 8) return AtiCanStatus::kBadDlc;
  const std::uint32_t cpf = load_be32(f.data.data());
  const std::uint32_t cpt = load_be32(f.data.data() + 4);
  if (cpf == 0 || cpt == 0) return AtiCanStatus::kBadCounts;
  cal_.counts_per_force = static_cast<double>(cpf);
  cal_.counts_per_torque = static_cast<double>(cpt);
  have_counts_ = true;
  return AtiCanStatus::kOk;
}

bool AtiCanCalibrationReader::complete() const noexcept { return have_counts_ && parts_ == (1U << 18) - 1U; }

AtiCanStatus AtiCanCalibrationReader::get(AtiCanCalibration& out) const noexcept {
  if (!complete()) return AtiCanStatus::kIncomplete;
  out = cal_;
  return AtiCanStatus::kOk;
}

AtiAssembleResult AtiCanAssembler::on_frame(const CanFrame& f) noexcept {
  const bool first = is(f, base_, AtiCanOpcode::kReadSg);
  const bool second = is(f, base_, AtiCanOpcode::kReadSgSecond);
  if (!first && !second) return AtiAssembleResult::kIgnored;
  // A request frame (dlc 0, same id as the first answer) seen on the bus is not an answer.
  if (first && f.dlc == 0) return AtiAssembleResult::kIgnored;
  const std::uint8_t* d = f.data.data();
  if (first) {
    if (f.dlc != 8) {
      ++bad_frames_;
      pending_ = false;
      return AtiAssembleResult::kBadDlc;
    }
    const bool restarted = pending_;
    building_.status = load_be16(d);
    building_.gauges[0] = load_be_i16(d + 2);
    building_.gauges[2] = load_be_i16(d + 4);
    building_.gauges[4] = load_be_i16(d + 6);
    pending_ = true;
    if (restarted) {
      ++restarts_;
      return AtiAssembleResult::kRestarted;
    }
    return AtiAssembleResult::kFirstHalf;
  }
  if (f.dlc != 6) {
    ++bad_frames_;
    pending_ = false;
    return AtiAssembleResult::kBadDlc;
  }
  if (!pending_) {
    ++orphans_;
    return AtiAssembleResult::kOrphan;
  }
  building_.gauges[1] = load_be_i16(d);
  building_.gauges[3] = load_be_i16(d + 2);
  building_.gauges[5] = load_be_i16(d + 4);
  building_.saturated_mask = 0;
  for (int i = 0; i < 6; ++i)
    if (building_.gauges[i] == 32767 || building_.gauges[i] == -32768)
      building_.saturated_mask = static_cast<std::uint8_t>(building_.saturated_mask | (1U << i));
  sample_ = building_;
  pending_ = false;
  ++samples_;
  return AtiAssembleResult::kSample;
}

AtiCanStatus ati_can_to_measurement(const AtiCanCalibration& cal, const AtiCanSample& sample,
                                    const std::array<double, 6>& bias_gauges, control::FtMeasurement& out) noexcept {
  if (!(cal.counts_per_force > 0.0) || !(cal.counts_per_torque > 0.0)) return AtiCanStatus::kBadCounts;
  control::Vector6d sg;
  for (int i = 0; i < 6; ++i) sg[i] = static_cast<double>(sample.gauges[i]) - bias_gauges[i];
  const control::Vector6d ft_counts = cal.M * sg;  // [Fx, Fy, Fz, Tx, Ty, Tz] counts
  control::Vector6d wrench_S;
  wrench_S.head<3>() = ft_counts.tail<3>() / cal.counts_per_torque;
  wrench_S.tail<3>() = ft_counts.head<3>() / cal.counts_per_force;
  // A non-finite bias or calibration (set through the API, never read off the bus) must not
  // become a wrench: nothing is written.
  if (!wrench_S.allFinite()) return AtiCanStatus::kNonFinite;
  out.wrench_S = wrench_S;
  out.saturated = sample.saturated();
  return AtiCanStatus::kOk;
}

}  // namespace dualarm::drivers
