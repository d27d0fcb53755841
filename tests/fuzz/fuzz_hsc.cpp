// HSC packets (drivers/hsc_protocol.hpp): the input is one datagram, and also the raw content of a
// command and a state to encode.
//  - peek_type, decode_command and decode_state agree on the first failure (docs/protocols.md's
//    validation order); at most one of the decoders accepts a datagram;
//  - a decoded packet is valid (finite values, no reserved bit, keep-alive with zero increments)
//    and encodes back to exactly the input bytes;
//  - every single-bit flip of an accepted datagram is rejected (CRC-32 detects them all);
//  - encode -> decode of any content the encoder accepts gives the content back bit for bit, and
//    the encoder refuses exactly the invalid content.
#include "fuzz_target.hpp"

#include <dualarm/drivers/hsc_protocol.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>

namespace {

using namespace dualarm::drivers;

template <std::size_t N>
bool bits_equal(const std::array<double, N>& a, const std::array<double, N>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * N) == 0;
}

template <std::size_t N>
bool all_finite(const std::array<double, N>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

bool command_valid(const HscCommand& c) {
  if ((c.flags & ~kHscCommandFlagsMask) != 0 || !all_finite(c.dq_rad)) return false;
  if (c.flags == 0)
    for (double x : c.dq_rad)
      if (x != 0.0) return false;
  return true;
}

bool state_valid(const HscState& s) {
  return (s.status & ~kHscStatusMask) == 0 && all_finite(s.q_rad) && all_finite(s.applied_dq_rad);
}

bool is_content_error(HscStatus s) {
  return s == HscStatus::kReservedBits || s == HscStatus::kBadKeepAlive || s == HscStatus::kNonFinite;
}

void check_datagram(std::span<const std::uint8_t> in) {
  HscMessageType type{};
  const HscStatus peek = peek_type(in, type);
  HscCommand cmd;
  HscState st;
  const HscStatus sc = decode_command(in, cmd);
  const HscStatus ss = decode_state(in, st);
  FUZZ_CHECK(!(sc == HscStatus::kOk && ss == HscStatus::kOk));
  if (peek != HscStatus::kOk) {
    FUZZ_CHECK(sc == peek);
    FUZZ_CHECK(ss == peek);
    return;
  }
  FUZZ_CHECK(type == HscMessageType::kCommand || type == HscMessageType::kState);
  const bool is_command = type == HscMessageType::kCommand;
  FUZZ_CHECK(in.size() == (is_command ? kHscCommandSize : kHscStateSize));
  FUZZ_CHECK((is_command ? ss : sc) == HscStatus::kBadType);
  const HscStatus s = is_command ? sc : ss;
  FUZZ_CHECK(s == HscStatus::kOk || is_content_error(s));
  if (s != HscStatus::kOk) return;

  std::array<std::uint8_t, kHscMaxPacketSize> out{};
  if (is_command) {
    FUZZ_CHECK(command_valid(cmd));
    FUZZ_CHECK(encode_command(cmd, out) == HscStatus::kOk);
  } else {
    FUZZ_CHECK(state_valid(st));
    FUZZ_CHECK(encode_state(st, out) == HscStatus::kOk);
  }
  FUZZ_CHECK(std::memcmp(out.data(), in.data(), in.size()) == 0);

  // Every single-bit error is detected (by the CRC, or earlier by a header check).
  std::array<std::uint8_t, kHscMaxPacketSize> flipped{};
  std::memcpy(flipped.data(), in.data(), in.size());
  const std::span<const std::uint8_t> f(flipped.data(), in.size());
  for (std::size_t bit = 0; bit < 8 * in.size(); ++bit) {
    const auto mask = static_cast<std::uint8_t>(1U << (bit % 8));
    flipped[bit / 8] ^= mask;
    HscCommand c2;
    HscState s2;
    FUZZ_CHECK(decode_command(f, c2) != HscStatus::kOk);
    FUZZ_CHECK(decode_state(f, s2) != HscStatus::kOk);
    flipped[bit / 8] ^= mask;
  }
}

void check_encode(dualarm::fuzz::ByteReader& r) {
  std::array<std::uint8_t, kHscMaxPacketSize> buf{};
  {
    HscCommand c;
    c.sequence = r.u32();
    c.flags = r.u32();
    // Small flags are the interesting ones; keep the raw word one time in four.
    if ((c.flags & 0x3U) != 0) c.flags = (c.flags >> 2) & 0x7U;
    for (double& x : c.dq_rad) x = r.f64();
    const HscStatus s = encode_command(c, buf);
    FUZZ_CHECK((s == HscStatus::kOk) == command_valid(c));
    FUZZ_CHECK(s == HscStatus::kOk || is_content_error(s));
    FUZZ_CHECK(encode_command(c, std::span<std::uint8_t>(buf.data(), kHscCommandSize - 1)) == HscStatus::kTruncated);
    if (s == HscStatus::kOk) {
      HscCommand back;
      FUZZ_CHECK(decode_command(std::span<const std::uint8_t>(buf.data(), kHscCommandSize), back) == HscStatus::kOk);
      FUZZ_CHECK(back.sequence == c.sequence && back.flags == c.flags && bits_equal(back.dq_rad, c.dq_rad));
    }
  }
  {
    HscState st;
    st.echoed_sequence = r.u32();
    st.robot_sequence = r.u32();
    st.status = r.u32();
    if ((st.status & 0x3U) != 0) st.status = (st.status >> 2) & kHscStatusMask;
    st.alarm_code = r.u32();
    for (double& x : st.q_rad) x = r.f64();
    for (double& x : st.applied_dq_rad) x = r.f64();
    const HscStatus s = encode_state(st, buf);
    FUZZ_CHECK((s == HscStatus::kOk) == state_valid(st));
    if (s == HscStatus::kOk) {
      HscState back;
      FUZZ_CHECK(decode_state(std::span<const std::uint8_t>(buf.data(), kHscStateSize), back) == HscStatus::kOk);
      FUZZ_CHECK(back.echoed_sequence == st.echoed_sequence && back.robot_sequence == st.robot_sequence &&
                 back.status == st.status && back.alarm_code == st.alarm_code && bits_equal(back.q_rad, st.q_rad) &&
                 bits_equal(back.applied_dq_rad, st.applied_dq_rad));
    }
  }
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_hsc) {
  check_datagram(std::span<const std::uint8_t>(data, size));
  dualarm::fuzz::ByteReader r(data, size);
  check_encode(r);
}
