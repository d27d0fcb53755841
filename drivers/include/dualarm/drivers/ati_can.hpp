#pragma once
/// @file ATI F/T over CAN (NETCANOEM protocol, ATI document 9610-05-1030). Standard 11-bit ids:
/// id = (base << 4) | opcode, base 7 bits (default 0x20), opcode 4 bits; payloads big-endian.
///   0x0 read SG data: request dlc 0; answered by opcode 0x0 (dlc 8: u16 status, i16 sg0, sg2, sg4)
///       then opcode 0x1 (dlc 6: i16 sg1, sg3, sg5)
///   0x2 read matrix row: request dlc 1 (row 0..5 = Fx..Tz); answered by 0x2 (f32 col 0, 1),
///       0x3 (f32 col 2, 3), 0x4 (f32 col 4, 5), IEEE-754 single, big-endian
///   0x5 read serial number: request dlc 0; answer dlc 8 ASCII
///   0x7 read counts per unit: request dlc 0; answer dlc 8: u32 counts per force, u32 per torque
///   0xF read firmware version: request dlc 0; answer dlc 4: u8 major, u8 minor, u16 build
/// F/T = M · (sg − bias) ./ [CPF, CPF, CPF, CPT, CPT, CPT]   (sg in gauge order sg0..sg5)
/// docs/protocols.md, section "ATI CAN", has the bus budget.

#include <dualarm/control/ft_source.hpp>

#include <array>
#include <cstdint>

namespace dualarm::drivers {

/// A classic CAN frame (not binary compatible with linux can_frame; the transport converts).
struct CanFrame {
  std::uint32_t id = 0;  ///< 11-bit standard id
  std::uint8_t dlc = 0;  ///< 0..8
  std::array<std::uint8_t, 8> data{};
};

inline constexpr std::uint8_t kAtiCanDefaultBase = 0x20;
inline constexpr std::uint8_t kAtiCanMaxBase = 0x7F;

enum class AtiCanOpcode : std::uint8_t {
  kReadSg = 0x0,           ///< request, and the first answer frame (status, sg0, sg2, sg4)
  kReadSgSecond = 0x1,     ///< second answer frame (sg1, sg3, sg5)
  kReadMatrix = 0x2,       ///< request (row), and answer columns 0, 1
  kMatrixColumns23 = 0x3,  ///< answer columns 2, 3
  kMatrixColumns45 = 0x4,  ///< answer columns 4, 5
  kReadSerial = 0x5,
  kSetActiveCalibration = 0x6,
  kReadCountsPerUnit = 0x7,
  kReadUnitCodes = 0x8,
  kReadFirmware = 0xF,
};

enum class AtiCanStatus : std::uint8_t {
  kOk = 0,
  kBadBaseId,    ///< base > 0x7F
  kBadArgument,  ///< opcode without a no-data request form, or matrix row > 5
  kWrongId,      ///< the frame's id is not the expected (base, opcode)
  kBadDlc,       ///< the frame's dlc is not the expected length
  kNonFinite,    ///< a NaN or Inf calibration coefficient
  kBadCounts,    ///< zero counts per unit
  kIncomplete,   ///< calibration not completely read yet
};

constexpr const char* to_string(AtiCanStatus s) noexcept {
  switch (s) {
    case AtiCanStatus::kOk: return "ok";
    case AtiCanStatus::kBadBaseId: return "bad_base_id";
    case AtiCanStatus::kBadArgument: return "bad_argument";
    case AtiCanStatus::kWrongId: return "wrong_id";
    case AtiCanStatus::kBadDlc: return "bad_dlc";
    case AtiCanStatus::kNonFinite: return "non_finite";
    case AtiCanStatus::kBadCounts: return "bad_counts";
    case AtiCanStatus::kIncomplete: return "incomplete";
  }
  return "unknown";
}

constexpr std::uint32_t ati_can_id(std::uint8_t base, AtiCanOpcode opcode) noexcept {
  return (static_cast<std::uint32_t>(base & kAtiCanMaxBase) << 4) | static_cast<std::uint32_t>(opcode);
}

/// Status word of the SG answer (u16). Bit names as in the NETCANOEM manual.
inline constexpr std::uint16_t kAtiCanWatchdogReset = 1U << 0;
inline constexpr std::uint16_t kAtiCanDacAdcTooHigh = 1U << 1;
inline constexpr std::uint16_t kAtiCanDacAdcTooLow = 1U << 2;
inline constexpr std::uint16_t kAtiCanArtificialGroundOutOfRange = 1U << 3;
inline constexpr std::uint16_t kAtiCanSupplyTooHigh = 1U << 4;
inline constexpr std::uint16_t kAtiCanSupplyTooLow = 1U << 5;
inline constexpr std::uint16_t kAtiCanBadActiveCalibration = 1U << 6;
inline constexpr std::uint16_t kAtiCanEepromFailure = 1U << 7;
inline constexpr std::uint16_t kAtiCanConfigurationInvalid = 1U << 8;
inline constexpr std::uint16_t kAtiCanTemperatureTooHigh = 1U << 11;
inline constexpr std::uint16_t kAtiCanTemperatureTooLow = 1U << 12;
inline constexpr std::uint16_t kAtiCanBusError = 1U << 14;
inline constexpr std::uint16_t kAtiCanAnyError = 1U << 15;

struct AtiCanStatusBits {
  bool any_error = false;                 ///< bit 15: summary; do not use the data
  bool watchdog_reset = false;            ///< bit 0
  bool supply_out_of_range = false;       ///< bits 4, 5
  bool bad_calibration = false;           ///< bits 6, 8 (bad active calibration, invalid configuration)
  bool hardware_fault = false;            ///< bits 1, 2, 3, 7 (DAC/ADC check, artificial ground, EEPROM)
  bool temperature_out_of_range = false;  ///< bits 11, 12
  bool can_bus_error = false;             ///< bit 14
  std::uint16_t raw = 0;
};

[[nodiscard]] constexpr AtiCanStatusBits decode_ati_can_status(std::uint16_t s) noexcept {
  auto any = [s](unsigned mask) { return (s & mask) != 0; };
  return {any(kAtiCanAnyError),
          any(kAtiCanWatchdogReset),
          any(kAtiCanSupplyTooHigh | kAtiCanSupplyTooLow),
          any(kAtiCanBadActiveCalibration | kAtiCanConfigurationInvalid),
          any(kAtiCanDacAdcTooHigh | kAtiCanDacAdcTooLow | kAtiCanArtificialGroundOutOfRange | kAtiCanEepromFailure),
          any(kAtiCanTemperatureTooHigh | kAtiCanTemperatureTooLow),
          any(kAtiCanBusError),
          s};
}

/// A data-less request (kReadSg, kReadSerial, kReadCountsPerUnit, kReadUnitCodes, kReadFirmware).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] AtiCanStatus encode_ati_request(std::uint8_t base, AtiCanOpcode opcode, CanFrame& out) noexcept;
/// Read one row (0..5 = Fx, Fy, Fz, Tx, Ty, Tz) of the active calibration matrix.
[[nodiscard]] AtiCanStatus encode_ati_matrix_request(std::uint8_t base, std::uint8_t row, CanFrame& out) noexcept;

struct AtiFirmwareVersion {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::uint16_t build = 0;
};

/// Answer decoders; `out` is written only on kOk. @note Real-time safe.
[[nodiscard]] AtiCanStatus decode_ati_serial(const CanFrame& f, std::uint8_t base, std::array<char, 8>& out) noexcept;
[[nodiscard]] AtiCanStatus decode_ati_firmware(const CanFrame& f, std::uint8_t base, AtiFirmwareVersion& out) noexcept;

/// The calibration: M maps gauges sg0..sg5 (columns) to Fx, Fy, Fz, Tx, Ty, Tz counts (rows).
struct AtiCanCalibration {
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  double counts_per_force = 0.0;   ///< [counts/N]
  double counts_per_torque = 0.0;  ///< [counts/(N m)]
};

/// Collects the start-up answers (18 matrix frames, one counts-per-unit frame) into a calibration.
/// Matrix answers carry no row index, so the caller passes the row it requested.
class AtiCanCalibrationReader {
 public:
  explicit AtiCanCalibrationReader(std::uint8_t base = kAtiCanDefaultBase) noexcept : base_(base) {}
  /// One of the 0x2/0x3/0x4 answers to the request for `row`.
  [[nodiscard]] AtiCanStatus on_matrix_frame(std::uint8_t row, const CanFrame& f) noexcept;
  /// The 0x7 answer.
  [[nodiscard]] AtiCanStatus on_counts_frame(const CanFrame& f) noexcept;
  [[nodiscard]] bool complete() const noexcept;
  /// @return kIncomplete until every part arrived, else kOk and `out`.
  [[nodiscard]] AtiCanStatus get(AtiCanCalibration& out) const noexcept;

 private:
  std::uint8_t base_;
  AtiCanCalibration cal_;
  std::uint32_t parts_ = 0;  // bit 3*row + part
  bool have_counts_ = false;
};

/// One strain-gauge reading, gauges reordered from wire order (0, 2, 4 | 1, 3, 5) to sg0..sg5.
struct AtiCanSample {
  std::uint16_t status = 0;
  std::array<std::int16_t, 6> gauges{};
  std::uint8_t saturated_mask = 0;  ///< bit i: gauge i at +32767 or -32768
  [[nodiscard]] bool saturated() const noexcept { return saturated_mask != 0; }
};

enum class AtiAssembleResult : std::uint8_t {
  kIgnored = 0,  ///< not an SG answer of this sensor
  kFirstHalf,    ///< status + sg0/2/4 stored; waiting for the second half
  kSample,       ///< second half matched a stored first half: sample() is a new complete sample
  kOrphan,       ///< second half without a first half: dropped
  kRestarted,    ///< first half while one was pending: the pending one is dropped, this one kept
  kBadDlc,       ///< an SG answer with the wrong length: dropped (and any pending half with it)
};

/// Pairs the two SG answer frames into samples. Pure; feed it every received frame.
/// @note Real-time safe: no allocation, no locks, no throw.
class AtiCanAssembler {
 public:
  explicit AtiCanAssembler(std::uint8_t base = kAtiCanDefaultBase) noexcept : base_(base) {}
  [[nodiscard]] AtiAssembleResult on_frame(const CanFrame& f) noexcept;
  /// The latest complete sample (valid after the first kSample).
  [[nodiscard]] const AtiCanSample& sample() const noexcept { return sample_; }
  void reset() noexcept { pending_ = false; }

  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_; }
  [[nodiscard]] std::uint64_t orphans() const noexcept { return orphans_; }
  [[nodiscard]] std::uint64_t restarts() const noexcept { return restarts_; }
  [[nodiscard]] std::uint64_t bad_frames() const noexcept { return bad_frames_; }

 private:
  std::uint8_t base_;
  bool pending_ = false;
  AtiCanSample building_;
  AtiCanSample sample_;
  std::uint64_t samples_ = 0;
  std::uint64_t orphans_ = 0;
  std::uint64_t restarts_ = 0;
  std::uint64_t bad_frames_ = 0;
};

/// wrench_S = [T; F] with [F; T] = M · (sg − bias_gauges) ./ [CPF ×3, CPT ×3]; saturated from the
/// gauges. sequence and t_ns are left to the caller. `out` is written only on kOk.
/// @return kBadCounts if the calibration has no counts per unit; kNonFinite (nothing written) if
/// the result is not finite (a non-finite bias or matrix entry).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] AtiCanStatus ati_can_to_measurement(const AtiCanCalibration& cal, const AtiCanSample& sample,
                                                  const std::array<double, 6>& bias_gauges,
                                                  control::FtMeasurement& out) noexcept;

}  // namespace dualarm::drivers
