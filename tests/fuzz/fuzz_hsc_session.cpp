// HSC session rules (HscSequenceTracker) driven by a stream of packets: the input is a tracker
// configuration and then operations (a packet with a small step or an arbitrary sequence, a
// corrupted packet, the end of a control cycle, a reset). Each packet is encoded and decoded
// with the real codec before its sequence reaches the tracker.
//  - a corrupted packet (one byte changed) is always rejected and never reaches the tracker;
//  - every result, every counter and the link state equal a reference model written from
//    docs/protocols.md ("Session rules") with 64-bit arithmetic;
//  - accepted + duplicates + old + jumps + dropped == packets fed; lost and dropped states latch.
#include "fuzz_target.hpp"

#include <dualarm/drivers/hsc_protocol.hpp>

#include <array>
#include <cstdint>

namespace {

using namespace dualarm::drivers;

// docs/protocols.md, "Session rules", written independently of the tracker.
struct Model {
  HscSessionConfig config;
  bool have = false;
  bool got = false;
  std::uint32_t last = 0;
  std::uint32_t missed = 0;
  HscLinkState state = HscLinkState::kWaiting;
  std::uint64_t accepted = 0, lost = 0, duplicates = 0, old = 0;

  HscSeqResult on_packet(std::uint32_t seq) {
    if (state == HscLinkState::kLost || state == HscLinkState::kDropped) return HscSeqResult::kDropped;
    if (!have) {
      have = got = true;
      last = seq;
      ++accepted;
      return HscSeqResult::kFirst;
    }
    std::int64_t d = (static_cast<std::int64_t>(seq) - static_cast<std::int64_t>(last)) % (std::int64_t{1} << 32);
    if (d < 0) d += std::int64_t{1} << 32;
    if (d >= (std::int64_t{1} << 31)) d -= std::int64_t{1} << 32;
    if (d == 0) {
      ++duplicates;
      return HscSeqResult::kDuplicate;
    }
    if (d < 0) {
      ++old;
      return HscSeqResult::kOld;
    }
    if (d > static_cast<std::int64_t>(config.max_jump)) {
      state = HscLinkState::kDropped;
      return HscSeqResult::kJump;
    }
    lost += static_cast<std::uint64_t>(d - 1);
    last = seq;
    got = true;
    ++accepted;
    return HscSeqResult::kAccepted;
  }

  HscLinkState end_cycle() {
    if (state == HscLinkState::kLost || state == HscLinkState::kDropped) return state;
    if (!have) return state = HscLinkState::kWaiting;
    if (got) {
      got = false;
      missed = 0;
      return state = HscLinkState::kOk;
    }
    ++missed;
    return state = missed >= config.loss_cycles ? HscLinkState::kLost : HscLinkState::kMissed;
  }
};

void check_same(const HscSequenceTracker& t, const Model& m, std::uint64_t fed, std::uint64_t jumps,
                std::uint64_t dropped) {
  FUZZ_CHECK(t.accepted() == m.accepted);
  FUZZ_CHECK(t.lost_packets() == m.lost);
  FUZZ_CHECK(t.duplicates() == m.duplicates);
  FUZZ_CHECK(t.old_packets() == m.old);
  FUZZ_CHECK(t.state() == m.state);
  FUZZ_CHECK(t.missed_cycles() == m.missed);
  if (m.have) FUZZ_CHECK(t.last_sequence() == m.last);
  FUZZ_CHECK(t.accepted() + t.duplicates() + t.old_packets() + jumps + dropped == fed);
}

// Encodes a command with `seq`, optionally changes one byte, decodes it. @return whether the
// decoder accepted it (and then `decoded` is its sequence).
bool through_codec(std::uint32_t seq, std::uint32_t flags, bool corrupt, std::uint8_t where, std::uint8_t xor_mask,
                   std::uint32_t& decoded) {
  HscCommand c;
  c.sequence = seq;
  c.flags = flags;
  if ((flags & kHscFlagMotion) != 0) c.dq_rad[static_cast<std::size_t>(seq % kHscJoints)] = 1e-4;
  std::array<std::uint8_t, kHscCommandSize> buf{};
  FUZZ_CHECK(encode_command(c, buf) == HscStatus::kOk);
  if (corrupt) buf[where % kHscCommandSize] ^= static_cast<std::uint8_t>(xor_mask | 1U);
  HscCommand out;
  const HscStatus s = decode_command(buf, out);
  if (corrupt) {
    FUZZ_CHECK(s != HscStatus::kOk);
    return false;
  }
  FUZZ_CHECK(s == HscStatus::kOk);
  FUZZ_CHECK(out.sequence == seq && out.flags == flags);
  decoded = out.sequence;
  return true;
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_hsc_session) {
  dualarm::fuzz::ByteReader r(data, size);
  HscSessionConfig config;
  config.max_jump = 1U + r.u8();
  config.loss_cycles = r.u8() % 32U;
  HscSequenceTracker t(config);
  Model m;
  m.config = config;
  std::uint64_t fed = 0, jumps = 0, dropped = 0;
  std::uint32_t next = r.u32();  // the peer's next sequence
  static constexpr std::array<std::uint32_t, 4> kFlags = {kHscFlagMotion, 0U, kHscFlagMotion | kHscFlagSessionStart,
                                                          kHscFlagStop};
  for (int ops = 0; !r.empty() && ops < 4096; ++ops) {
    const std::uint8_t op = r.u8();
    std::uint32_t seq = 0;
    bool send = false;
    bool corrupt = false;
    std::uint8_t where = 0, mask = 0;
    switch (op % 5U) {
      case 0:  // -128..127 from the peer's next sequence (0: in order; else gaps, duplicates, old)
        seq = next + static_cast<std::uint32_t>(static_cast<std::int8_t>(r.u8()));
        send = true;
        break;
      case 1:  // an arbitrary sequence (restart, wrap, impostor)
        seq = r.u32();
        send = true;
        break;
      case 2:
        seq = next;
        send = true;
        corrupt = true;
        where = r.u8();
        mask = r.u8();
        break;
      case 3: {
        const HscLinkState expected = m.end_cycle();
        FUZZ_CHECK(t.end_cycle() == expected);
        break;
      }
      default:
        if ((op >> 3) == 0) {
          t.reset();
          m = Model{};
          m.config = config;
          fed = jumps = dropped = 0;
        } else {
          seq = next + 1U;
          send = true;
        }
        break;
    }
    if (send) {
      std::uint32_t decoded = 0;
      if (through_codec(seq, kFlags[(op >> 5) % kFlags.size()], corrupt, where, mask, decoded)) {
        ++fed;
        const HscSeqResult expected = m.on_packet(decoded);
        const HscSeqResult got = t.on_packet(decoded);
        FUZZ_CHECK(got == expected);
        if (got == HscSeqResult::kJump) ++jumps;
        if (got == HscSeqResult::kDropped) ++dropped;
        next = seq + 1U;
      }
    }
    check_same(t, m, fed, jumps, dropped);
  }
}
