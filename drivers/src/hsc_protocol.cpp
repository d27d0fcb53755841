#include <dualarm/drivers/detail/bytes.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>

#include <cmath>

namespace dualarm::drivers {
namespace {

using namespace detail;

constexpr std::array<std::uint32_t, 256> make_crc_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? (0xEDB88320U ^ (c >> 1)) : (c >> 1);
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

constexpr std::size_t size_of(HscMessageType type) noexcept {
  return type == HscMessageType::kCommand ? kHscCommandSize : kHscStateSize;
}

template <std::size_t N>
bool all_finite(const std::array<double, N>& v) noexcept {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void write_header(std::uint8_t* p, HscMessageType type) noexcept {
  store_le32(p + 0, kHscMagic);
  store_le16(p + 4, kHscVersion);
  store_le16(p + 6, static_cast<std::uint16_t>(type));
  store_le16(p + 8, static_cast<std::uint16_t>(size_of(type)));
  store_le16(p + 10, 0);
}

void write_crc(std::uint8_t* p, std::size_t size) noexcept { store_le32(p + size - 4, crc32_iso_hdlc({p, size - 4})); }

// Header and checksum; on kOk `type` is the (known) message type and in.size() its exact size.
HscStatus check_frame(std::span<const std::uint8_t> in, HscMessageType& type) noexcept {
  if (in.size() < kHscHeaderSize) return HscStatus::kTruncated;
  const std::uint8_t* p = in.data();
  if (load_le32(p) != kHscMagic) return HscStatus::kBadMagic;
  if (load_le16(p + 4) != kHscVersion) return HscStatus::kBadVersion;
  const std::uint16_t raw_type = load_le16(p + 6);
  if (raw_type != static_cast<std::uint16_t>(HscMessageType::kCommand) &&
      raw_type != static_cast<std::uint16_t>(HscMessageType::kState))
    return HscStatus::kBadType;
  type = static_cast<HscMessageType>(raw_type);
  const std::size_t expected = size_of(type);
  if (load_le16(p + 8) != expected || in.size() != expected) return HscStatus::kBadLength;
  if (load_le32(p + expected - 4) != crc32_iso_hdlc(in.first(expected - 4))) return HscStatus::kBadChecksum;
  if (load_le16(p + 10) != 0) return HscStatus::kReservedBits;
  return HscStatus::kOk;
}

HscStatus validate(const HscCommand& c) noexcept {
  if ((c.flags & ~kHscCommandFlagsMask) != 0) return HscStatus::kReservedBits;
  if (!all_finite(c.dq_rad)) return HscStatus::kNonFinite;
  if (c.flags == 0)
    for (double x : c.dq_rad)
      if (x != 0.0) return HscStatus::kBadKeepAlive;
  return HscStatus::kOk;
}

HscStatus validate(const HscState& s) noexcept {
  if ((s.status & ~kHscStatusMask) != 0) return HscStatus::kReservedBits;
  if (!all_finite(s.q_rad) || !all_finite(s.applied_dq_rad)) return HscStatus::kNonFinite;
  return HscStatus::kOk;
}

}  // namespace

std::uint32_t crc32_iso_hdlc(std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::uint8_t b : bytes) c = kCrcTable[(c ^ b) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

HscStatus encode_command(const HscCommand& cmd, std::span<std::uint8_t> out) noexcept {
  if (out.size() < kHscCommandSize) return HscStatus::kTruncated;
  if (const HscStatus s = validate(cmd); s != HscStatus::kOk) return s;
  std::uint8_t* p = out.data();
  write_header(p, HscMessageType::kCommand);
  store_le32(p + 12, cmd.sequence);
  store_le32(p + 16, cmd.flags);
  for (int j = 0; j < kHscJoints; ++j) store_le_f64(p + 20 + 8 * j, cmd.dq_rad[j]);
  write_crc(p, kHscCommandSize);
  return HscStatus::kOk;
}

HscStatus encode_state(const HscState& state, std::span<std::uint8_t> out) noexcept {
  if (out.size() < kHscStateSize) return HscStatus::kTruncated;
  if (const HscStatus s = validate(state); s != HscStatus::kOk) return s;
  std::uint8_t* p = out.data();
  write_header(p, HscMessageType::kState);
  store_le32(p + 12, state.echoed_sequence);
  store_le32(p + 16, state.robot_sequence);
  store_le32(p + 20, state.status);
  store_le32(p + 24, state.alarm_code);
  for (int j = 0; j < kHscJoints; ++j) store_le_f64(p + 28 + 8 * j, state.q_rad[j]);
  for (int j = 0; j < kHscJoints; ++j) store_le_f64(p + 148 + 8 * j, state.applied_dq_rad[j]);
  write_crc(p, kHscStateSize);
  return HscStatus::kOk;
}

HscStatus peek_type(std::span<const std::uint8_t> in, HscMessageType& type) noexcept { return check_frame(in, type); }

HscStatus decode_command(std::span<const std::uint8_t> in, HscCommand& out) noexcept {
  HscMessageType type{};
  if (const HscStatus s = check_frame(in, type); s != HscStatus::kOk) return s;
  if (type != HscMessageType::kCommand) return HscStatus::kBadType;
  const std::uint8_t* p = in.data();
  HscCommand c;
  c.sequence = load_le32(p + 12);
  c.flags = load_le32(p + 16);
  for (int j = 0; j < kHscJoints; ++j) c.dq_rad[j] = load_le_f64(p + 20 + 8 * j);
  if (const HscStatus s = validate(c); s != HscStatus::kOk) return s;
  out = c;
  return HscStatus::kOk;
}

HscStatus decode_state(std::span<const std::uint8_t> in, HscState& out) noexcept {
  HscMessageType type{};
  if (const HscStatus s = check_frame(in, type); s != HscStatus::kOk) return s;
  if (type != HscMessageType::kState) return HscStatus::kBadType;
  const std::uint8_t* p = in.data();
  HscState st;
  st.echoed_sequence = load_le32(p + 12);
  st.robot_sequence = load_le32(p + 16);
  st.status = load_le32(p + 20);
  st.alarm_code = load_le32(p + 24);
  for (int j = 0; j < kHscJoints; ++j) st.q_rad[j] = load_le_f64(p + 28 + 8 * j);
  for (int j = 0; j < kHscJoints; ++j) st.applied_dq_rad[j] = load_le_f64(p + 148 + 8 * j);
  if (const HscStatus s = validate(st); s != HscStatus::kOk) return s;
  out = st;
  return HscStatus::kOk;
}

HscSeqResult HscSequenceTracker::on_packet(std::uint32_t sequence) noexcept {
  if (state_ == HscLinkState::kLost || state_ == HscLinkState::kDropped) return HscSeqResult::kDropped;
  if (!have_session_) {
    have_session_ = true;
    last_ = sequence;
    got_this_cycle_ = true;
    ++accepted_;
    return HscSeqResult::kFirst;
  }
  const std::int32_t d = sequence_distance(last_, sequence);
  if (d == 0) {
    ++duplicates_;
    return HscSeqResult::kDuplicate;
  }
  if (d < 0) {
    ++old_;
    return HscSeqResult::kOld;
  }
  if (static_cast<std::uint32_t>(d) > config_.max_jump) {
    state_ = HscLinkState::kDropped;
    return HscSeqResult::kJump;
  }
  lost_ += static_cast<std::uint32_t>(d) - 1U;
  last_ = sequence;
  got_this_cycle_ = true;
  ++accepted_;
  return HscSeqResult::kAccepted;
}

HscLinkState HscSequenceTracker::end_cycle() noexcept {
  if (state_ == HscLinkState::kLost || state_ == HscLinkState::kDropped) return state_;
  if (!have_session_) return state_ = HscLinkState::kWaiting;
  if (got_this_cycle_) {
    got_this_cycle_ = false;
    missed_ = 0;
    return state_ = HscLinkState::kOk;
  }
  ++missed_;
  return state_ = (missed_ >= config_.loss_cycles ? HscLinkState::kLost : HscLinkState::kMissed);
}

void HscSequenceTracker::reset() noexcept {
  const HscSessionConfig c = config_;
  *this = HscSequenceTracker(c);
}

}  // namespace dualarm::drivers
