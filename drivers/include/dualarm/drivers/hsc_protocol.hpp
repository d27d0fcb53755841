#pragma once
/// @file The HSC-over-UDP wire format (dualarm's own; the Motoman HSC has no public one) and its
/// session rules. docs/protocols.md, section "HSC link", is the normative description; this header
/// implements it. Every function here is pure: it reads and writes caller-provided bytes only.
///
/// Packet layout (all fields little-endian, no padding, fixed size per message type):
///   header  [0,12)   magic u32 = 0x53484144 ("DAHS" on the wire), version u16 = 1,
///                    type u16 (1 command, 2 state), length u16 (total bytes), reserved u16 = 0
///   command [12,144) sequence u32, flags u32, dq[15] f64 [rad], crc32 u32 at [140,144)
///   state   [12,272) echoed_sequence u32, robot_sequence u32, status u32, alarm_code u32,
///                    q[15] f64 [rad], applied_dq[15] f64 [rad], crc32 u32 at [268,272)
///   crc32 = CRC-32/ISO-HDLC over bytes [0, length - 4) (check value 0xCBF43926 for "123456789").

#include <dualarm/control/types.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace dualarm::drivers {

inline constexpr std::uint32_t kHscMagic = 0x53484144U;  ///< bytes 'D','A','H','S'
inline constexpr std::uint16_t kHscVersion = 1;
inline constexpr std::size_t kHscHeaderSize = 12;
inline constexpr std::size_t kHscCommandSize = 144;
inline constexpr std::size_t kHscStateSize = 272;
inline constexpr std::size_t kHscMaxPacketSize = kHscStateSize;
inline constexpr int kHscJoints = control::kNumJoints;

enum class HscMessageType : std::uint16_t { kCommand = 1, kState = 2 };

/// Command flags (u32). All zero = keep-alive: the robot applies nothing and only refreshes its
/// link watchdog; the increments must then be all zero.
inline constexpr std::uint32_t kHscFlagMotion = 1U << 0;        ///< apply dq this period
inline constexpr std::uint32_t kHscFlagSessionStart = 1U << 1;  ///< first packet of a session
inline constexpr std::uint32_t kHscFlagStop = 1U << 2;          ///< controller requests a stop
inline constexpr std::uint32_t kHscCommandFlagsMask = kHscFlagMotion | kHscFlagSessionStart | kHscFlagStop;

/// State status word bits (u32). Bits not listed are reserved and sent as zero.
inline constexpr std::uint32_t kHscStatusServoOn = 1U << 0;         ///< servo power on
inline constexpr std::uint32_t kHscStatusHscActive = 1U << 1;       ///< HSC mode running, increments applied
inline constexpr std::uint32_t kHscStatusError = 1U << 2;           ///< controller alarm (alarm_code != 0)
inline constexpr std::uint32_t kHscStatusEstop = 1U << 3;           ///< emergency stop pressed / active
inline constexpr std::uint32_t kHscStatusHold = 1U << 4;            ///< hold active (motion suppressed)
inline constexpr std::uint32_t kHscStatusLimit = 1U << 5;           ///< an increment was clipped (limit)
inline constexpr std::uint32_t kHscStatusCommandTimeout = 1U << 6;  ///< bridge saw K missed commands
inline constexpr std::uint32_t kHscStatusMask = 0x7FU;

/// Result of an encode or decode. Never thrown. Decoders check in this order and report the first
/// failure: size, magic, version, type, length, checksum, reserved bits/flags, values.
enum class HscStatus : std::uint8_t {
  kOk = 0,
  kTruncated,     ///< buffer shorter than the header (decode) or than the packet (encode)
  kBadMagic,      ///< magic field != kHscMagic
  kBadVersion,    ///< version != kHscVersion
  kBadType,       ///< unknown type, or not the type the caller decodes
  kBadLength,     ///< length field != the type's size, or buffer size != length field
  kBadChecksum,   ///< CRC-32 mismatch
  kReservedBits,  ///< reserved header field, flag or status bit not zero
  kBadKeepAlive,  ///< flags == 0 (keep-alive) with a non-zero increment
  kNonFinite,     ///< NaN or Inf in a joint value
};

constexpr const char* to_string(HscStatus s) noexcept {
  switch (s) {
    case HscStatus::kOk: return "ok";
    case HscStatus::kTruncated: return "truncated";
    case HscStatus::kBadMagic: return "bad_magic";
    case HscStatus::kBadVersion: return "bad_version";
    case HscStatus::kBadType: return "bad_type";
    case HscStatus::kBadLength: return "bad_length";
    case HscStatus::kBadChecksum: return "bad_checksum";
    case HscStatus::kReservedBits: return "reserved_bits";
    case HscStatus::kBadKeepAlive: return "bad_keep_alive";
    case HscStatus::kNonFinite: return "non_finite";
  }
  return "unknown";
}

/// Controller -> robot, one per 2 ms period.
struct HscCommand {
  std::uint32_t sequence = 0;               ///< controller sequence, +1 per packet (wraps)
  std::uint32_t flags = 0;                  ///< kHscFlag*; 0 = keep-alive
  std::array<double, kHscJoints> dq_rad{};  ///< joint increments for this period [rad]
};

/// Robot -> controller, one per robot period (answering the latest command).
struct HscState {
  std::uint32_t echoed_sequence = 0;                ///< sequence of the last command the robot accepted
  std::uint32_t robot_sequence = 0;                 ///< robot-side sequence, +1 per packet (wraps)
  std::uint32_t status = 0;                         ///< kHscStatus* bits
  std::uint32_t alarm_code = 0;                     ///< robot controller alarm number, 0 = none
  std::array<double, kHscJoints> q_rad{};           ///< measured joint angles [rad], order of types.hpp
  std::array<double, kHscJoints> applied_dq_rad{};  ///< increments applied in the last period [rad]
};

/// CRC-32/ISO-HDLC (poly 0x04C11DB7 reflected = 0xEDB88320, init 0xFFFFFFFF, xorout 0xFFFFFFFF).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] std::uint32_t crc32_iso_hdlc(std::span<const std::uint8_t> bytes) noexcept;

/// Writes `cmd` into out[0, kHscCommandSize). @return kTruncated if out is too small; kNonFinite,
/// kReservedBits or kBadKeepAlive if `cmd` is invalid (nothing meaningful is written then).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] HscStatus encode_command(const HscCommand& cmd, std::span<std::uint8_t> out) noexcept;
/// Writes `state` into out[0, kHscStateSize). Same rules as encode_command.
[[nodiscard]] HscStatus encode_state(const HscState& state, std::span<std::uint8_t> out) noexcept;

/// Parses one datagram (its exact bytes) as a command. `out` is written only on kOk.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] HscStatus decode_command(std::span<const std::uint8_t> in, HscCommand& out) noexcept;
/// Parses one datagram as a robot state. `out` is written only on kOk.
[[nodiscard]] HscStatus decode_state(std::span<const std::uint8_t> in, HscState& out) noexcept;

/// The message type of a datagram after validating header and checksum (for a receiver that accepts
/// both). @return kOk and sets `type`, or the first header/checksum error.
[[nodiscard]] HscStatus peek_type(std::span<const std::uint8_t> in, HscMessageType& type) noexcept;

/// Session rules, applied by each receiver to the sequence numbers of the peer's packets (the
/// controller to robot_sequence, the robot bridge to the command sequence). Defaults:
/// max_jump 50 packets (100 ms at 500 Hz: more than any real reordering or loss burst the link is
/// allowed to survive, so a larger forward jump means the peer restarted or is someone else);
/// loss_cycles K = 20 (40 ms at 500 Hz; see docs/protocols.md for the choice).
struct HscSessionConfig {
  std::uint32_t max_jump = 50;     ///< largest accepted forward step (1 = no gap)
  std::uint32_t loss_cycles = 20;  ///< consecutive cycles without an accepted packet -> lost
};

/// What on_packet() did with one sequence number.
enum class HscSeqResult : std::uint8_t {
  kAccepted = 0,  ///< in order (or with a gap <= max_jump, counted as lost packets); use the packet
  kFirst,         ///< first packet of a session: accepted, the session starts
  kDuplicate,     ///< same sequence as the last accepted one: ignore the packet
  kOld,           ///< behind the last accepted one (reordered / late): ignore the packet
  kJump,          ///< forward jump > max_jump: the session is dropped (latched until reset())
  kDropped,       ///< the session was already dropped or lost: ignore until reset()
};

/// State of the link after end_cycle().
enum class HscLinkState : std::uint8_t {
  kWaiting = 0,  ///< no session yet (no missed-cycle counting before the first packet)
  kOk,           ///< a packet was accepted this cycle
  kMissed,       ///< none this cycle, fewer than loss_cycles in a row
  kLost,         ///< loss_cycles cycles in a row without a packet (latched until reset())
  kDropped,      ///< the session was dropped by a jump (latched until reset())
};

/// Pure sequence state machine; wraparound-safe on the uint32 circle (distance as int32).
/// Call on_packet() for each valid packet, then end_cycle() once per control cycle.
/// @note Real-time safe: no allocation, no locks, no throw.
class HscSequenceTracker {
 public:
  explicit HscSequenceTracker(HscSessionConfig config = {}) noexcept : config_(config) {}

  [[nodiscard]] HscSeqResult on_packet(std::uint32_t sequence) noexcept;
  [[nodiscard]] HscLinkState end_cycle() noexcept;
  /// Forget the session (after kLost/kDropped, or when a new session starts by agreement).
  void reset() noexcept;

  [[nodiscard]] HscLinkState state() const noexcept { return state_; }
  [[nodiscard]] std::uint32_t last_sequence() const noexcept { return last_; }
  [[nodiscard]] std::uint64_t accepted() const noexcept { return accepted_; }
  [[nodiscard]] std::uint64_t lost_packets() const noexcept { return lost_; }  ///< gaps in sequence
  [[nodiscard]] std::uint64_t duplicates() const noexcept { return duplicates_; }
  [[nodiscard]] std::uint64_t old_packets() const noexcept { return old_; }
  [[nodiscard]] std::uint32_t missed_cycles() const noexcept { return missed_; }  ///< current run
  [[nodiscard]] const HscSessionConfig& config() const noexcept { return config_; }

 private:
  HscSessionConfig config_;
  HscLinkState state_ = HscLinkState::kWaiting;
  bool have_session_ = false;
  bool got_this_cycle_ = false;
  std::uint32_t last_ = 0;
  std::uint32_t missed_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t old_ = 0;
};

}  // namespace dualarm::drivers
