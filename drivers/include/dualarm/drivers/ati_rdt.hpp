#pragma once
/// @file ATI Net F/T / Axia80 RDT (Raw Data Transfer) over UDP: port 49152, big-endian.
///   request (8 bytes, host -> sensor): u16 header 0x1234, u16 command, u32 sample_count
///     (0 = stream until stopped)
///   record (36 bytes, sensor -> host): u32 rdt_sequence, u32 ft_sequence, u32 status,
///     i32 Fx, Fy, Fz, Tx, Ty, Tz [counts]
/// Force = counts / counts_per_force [N], torque = counts / counts_per_torque [N m]; both come from
/// the sensor's configuration (default 1,000,000). docs/protocols.md, section "ATI RDT".

#include <dualarm/control/ft_source.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace dualarm::drivers {

inline constexpr std::uint16_t kRdtPort = 49152;
inline constexpr std::uint16_t kRdtRequestHeader = 0x1234;
inline constexpr std::size_t kRdtRequestSize = 8;
inline constexpr std::size_t kRdtRecordSize = 36;

enum class RdtCommand : std::uint16_t {
  kStopStreaming = 0x0000,
  kStartRealTimeStreaming = 0x0002,
  kSetSoftwareBias = 0x0042,
};

enum class RdtStatus : std::uint8_t {
  kOk = 0,
  kBadCommand,  ///< not one of RdtCommand's values (encode)
  kBadLength,   ///< datagram size != 36 (decode)
  kBadScale,    ///< counts per unit not finite and > 0, or so small that 2^31 counts overflow
};

constexpr const char* to_string(RdtStatus s) noexcept {
  switch (s) {
    case RdtStatus::kOk: return "ok";
    case RdtStatus::kBadCommand: return "bad_command";
    case RdtStatus::kBadLength: return "bad_length";
    case RdtStatus::kBadScale: return "bad_scale";
  }
  return "unknown";
}

/// One record as on the wire (counts), order Fx, Fy, Fz, Tx, Ty, Tz.
struct RdtRecord {
  std::uint32_t rdt_sequence = 0;  ///< +1 per RDT datagram sent (wraps)
  std::uint32_t ft_sequence = 0;   ///< +1 per internal F/T sample (wraps)
  std::uint32_t status = 0;        ///< system status word, see RdtStatusBits
  std::array<std::int32_t, 6> counts{};
};

/// Status word bits used by dualarm (Net F/T system status code). Bit 31 summarises any error;
/// bit 17 is gauge saturation; bit 16 a latched monitor condition. The other bits are kept raw.
inline constexpr std::uint32_t kRdtStatusError = 1U << 31;
inline constexpr std::uint32_t kRdtStatusSaturation = 1U << 17;
inline constexpr std::uint32_t kRdtStatusMonitorLatched = 1U << 16;

struct RdtStatusBits {
  bool error = false;            ///< bit 31
  bool saturation = false;       ///< bit 17
  bool monitor_latched = false;  ///< bit 16
  std::uint32_t raw = 0;         ///< the whole word
};

[[nodiscard]] constexpr RdtStatusBits decode_rdt_status(std::uint32_t status) noexcept {
  return {(status & kRdtStatusError) != 0, (status & kRdtStatusSaturation) != 0,
          (status & kRdtStatusMonitorLatched) != 0, status};
}

/// Counts per unit from the sensor configuration (Net F/T web page / netftapi2.xml).
struct RdtScale {
  double counts_per_force = 1'000'000.0;   ///< [counts/N]
  double counts_per_torque = 1'000'000.0;  ///< [counts/(N m)]
};

/// Writes the 8-byte request. sample_count 0 = infinite (for kStartRealTimeStreaming).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] RdtStatus encode_rdt_request(RdtCommand command, std::uint32_t sample_count,
                                           std::array<std::uint8_t, kRdtRequestSize>& out) noexcept;

/// Parses one datagram (its exact bytes). `out` is written only on kOk.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] RdtStatus decode_rdt_record(std::span<const std::uint8_t> in, RdtRecord& out) noexcept;

/// The sensor's side (for simulators and bridges): writes one 36-byte record.
/// @note Real-time safe: no allocation, no locks, no throw.
void encode_rdt_record(const RdtRecord& record, std::array<std::uint8_t, kRdtRecordSize>& out) noexcept;

/// The sensor's side: parses one 8-byte request. kBadLength if the size is not 8, kBadCommand if
/// the header is not 0x1234 or the command is not one of RdtCommand's values. `command` and
/// `sample_count` are written only on kOk. @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] RdtStatus decode_rdt_request(std::span<const std::uint8_t> in, RdtCommand& command,
                                           std::uint32_t& sample_count) noexcept;

/// SI measurement -> record counts (the inverse of rdt_to_measurement, rounded and saturated to
/// int32); saturation sets status bit 17. For simulators. @note Real-time safe.
[[nodiscard]] RdtStatus measurement_to_rdt(const control::FtMeasurement& m, const RdtScale& scale,
                                           RdtRecord& out) noexcept;

/// Record -> measurement in SI: wrench_S = [Tx, Ty, Tz, Fx, Fy, Fz] (control::FtMeasurement's
/// [torque; force] order) = [T counts / counts_per_torque; F counts / counts_per_force];
/// sequence = rdt_sequence; saturated = status bit 17; t_ns is left to the caller (receive time).
/// `out` is written only on kOk. @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] RdtStatus rdt_to_measurement(const RdtRecord& record, const RdtScale& scale,
                                           control::FtMeasurement& out) noexcept;

/// What on_record() made of one rdt_sequence.
enum class RdtSeqResult : std::uint8_t {
  kFirst = 0,   ///< first record (or first after reset/restart): use it
  kInOrder,     ///< the next one: use it
  kGap,         ///< ahead with a gap: use it; gap - 1 records counted lost
  kOutOfOrder,  ///< behind or equal to the newest (late or duplicate): drop it
  kRestart,     ///< a step beyond restart_threshold either way: the stream restarted; use it
};

struct RdtTrackerConfig {
  /// |distance| above this is a sensor restart, not loss (the sequence restarts when streaming is
  /// started again). 10,000 records = 1.4 s at the 7 kHz maximum rate.
  std::uint32_t restart_threshold = 10'000;
  /// Consecutive control cycles without a new record before the stream is declared stale.
  /// 5 cycles = 10 ms at 500 Hz, i.e. > 10 missing records even at a 1 kHz RDT rate.
  std::uint32_t stale_cycles = 5;
};

/// Wraparound-safe accounting of one RDT stream (distance on the uint32 circle as int32).
/// @note Real-time safe: no allocation, no locks, no throw.
class RdtSequenceTracker {
 public:
  explicit RdtSequenceTracker(RdtTrackerConfig config = {}) noexcept : config_(config) {}

  [[nodiscard]] RdtSeqResult on_record(std::uint32_t rdt_sequence) noexcept;
  /// Once per control cycle. @return true while the stream is stale (no record for stale_cycles
  /// cycles in a row, or none yet since the first end_cycle()).
  [[nodiscard]] bool end_cycle() noexcept;
  void reset() noexcept { *this = RdtSequenceTracker(config_); }

  [[nodiscard]] std::uint64_t received() const noexcept { return received_; }  ///< used records
  [[nodiscard]] std::uint64_t lost() const noexcept { return lost_; }
  [[nodiscard]] std::uint64_t out_of_order() const noexcept { return out_of_order_; }
  [[nodiscard]] std::uint64_t restarts() const noexcept { return restarts_; }
  [[nodiscard]] std::uint32_t last_sequence() const noexcept { return last_; }
  [[nodiscard]] bool stale() const noexcept { return stale_; }

 private:
  RdtTrackerConfig config_;
  bool have_ = false;
  bool got_this_cycle_ = false;
  bool stale_ = true;
  std::uint32_t last_ = 0;
  std::uint32_t missed_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t out_of_order_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace dualarm::drivers
