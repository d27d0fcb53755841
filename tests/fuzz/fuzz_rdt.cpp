// ATI RDT (drivers/ati_rdt.hpp): the input is a request to encode, a scale, a tracker
// configuration and then a stream of datagrams (each prefixed by its length, most of them 36
// bytes) and control-cycle ends.
//  - the request encoder accepts exactly the three commands and writes the documented bytes;
//  - a datagram decodes iff it is 36 bytes, to the big-endian fields read independently here,
//    and encode_rdt_record (the sensor side) writes exactly those bytes back;
//  - decode_rdt_request (the sensor side) accepts exactly 8 bytes with the 0x1234 header and a
//    known command, and the request encoder reproduces them;
//  - rdt_to_measurement accepts exactly the usable scales (finite, > 0, 2^31 / scale finite), then
//    gives the counts divided by the scale in [T; F] order, finite, with the saturation bit and
//    the sequence;
//  - RdtSequenceTracker's results, counters and staleness equal a reference model written from
//    docs/protocols.md with 64-bit arithmetic, and received + out_of_order == records fed.
#include "fuzz_target.hpp"

#include <dualarm/drivers/ati_rdt.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace {

using namespace dualarm::drivers;

std::uint32_t be32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | p[i];
  return v;
}

struct Model {
  RdtTrackerConfig config;
  bool have = false, got = false, stale = true;
  std::uint32_t last = 0, missed = 0;
  std::uint64_t received = 0, lost = 0, out_of_order = 0, restarts = 0;

  RdtSeqResult on_record(std::uint32_t seq) {
    if (!have) {
      have = got = true;
      last = seq;
      ++received;
      return RdtSeqResult::kFirst;
    }
    std::int64_t d = (static_cast<std::int64_t>(seq) - static_cast<std::int64_t>(last)) % (std::int64_t{1} << 32);
    if (d < 0) d += std::int64_t{1} << 32;
    if (d >= (std::int64_t{1} << 31)) d -= std::int64_t{1} << 32;
    const std::int64_t mag = d < 0 ? -d : d;
    if (mag > static_cast<std::int64_t>(config.restart_threshold)) {
      last = seq;
      got = true;
      ++received;
      ++restarts;
      return RdtSeqResult::kRestart;
    }
    if (d <= 0) {
      ++out_of_order;
      return RdtSeqResult::kOutOfOrder;
    }
    last = seq;
    got = true;
    ++received;
    if (d == 1) return RdtSeqResult::kInOrder;
    lost += static_cast<std::uint64_t>(d - 1);
    return RdtSeqResult::kGap;
  }

  bool end_cycle() {
    if (got) {
      got = false;
      missed = 0;
      stale = false;
    } else if (have) {
      ++missed;
      if (missed >= config.stale_cycles) stale = true;
    }
    return stale;
  }
};

void check_request(dualarm::fuzz::ByteReader& r) {
  const std::uint16_t raw = r.u16();
  const std::uint16_t command = (raw & 0x8000U) != 0 ? raw : static_cast<std::uint16_t>(raw & 0x43U);
  const std::uint32_t count = r.u32();
  std::array<std::uint8_t, kRdtRequestSize> out{};
  const RdtStatus s = encode_rdt_request(static_cast<RdtCommand>(command), count, out);
  const bool known = command == 0x0000 || command == 0x0002 || command == 0x0042;
  FUZZ_CHECK((s == RdtStatus::kOk) == known);
  if (!known) {
    FUZZ_CHECK(s == RdtStatus::kBadCommand);
    return;
  }
  FUZZ_CHECK(out[0] == 0x12 && out[1] == 0x34);
  FUZZ_CHECK(((out[2] << 8) | out[3]) == command);
  FUZZ_CHECK(be32(out.data() + 4) == count);
}

// The sensor side's request parser (hostsim's simulated sensor): accepts exactly 8 bytes with the
// 0x1234 header and a known command, and the request encoder writes the same bytes back.
void check_sensor_side_request(std::span<const std::uint8_t> in) {
  RdtCommand command = RdtCommand::kStopStreaming;
  std::uint32_t count = 0xC0FFEEU;
  const RdtStatus s = decode_rdt_request(in, command, count);
  if (in.size() != kRdtRequestSize) {
    FUZZ_CHECK(s == RdtStatus::kBadLength);
    return;
  }
  const unsigned raw = (static_cast<unsigned>(in[2]) << 8) | in[3];
  const bool ok = in[0] == 0x12 && in[1] == 0x34 && (raw == 0x0000 || raw == 0x0002 || raw == 0x0042);
  FUZZ_CHECK((s == RdtStatus::kOk) == ok);
  if (!ok) {
    FUZZ_CHECK(s == RdtStatus::kBadCommand && count == 0xC0FFEEU);
    return;
  }
  std::array<std::uint8_t, kRdtRequestSize> out{};
  FUZZ_CHECK(encode_rdt_request(command, count, out) == RdtStatus::kOk);
  FUZZ_CHECK(std::memcmp(out.data(), in.data(), kRdtRequestSize) == 0);
}

void check_measurement(const RdtRecord& rec, const RdtScale& scale) {
  dualarm::control::FtMeasurement m;
  m.sequence = ~rec.rdt_sequence;
  const RdtStatus s = rdt_to_measurement(rec, scale, m);
  // Usable: finite, positive, and the largest count (2^31) divided by it still finite.
  const auto usable = [](double c) { return std::isfinite(c) && c > 0.0 && std::isfinite(2147483648.0 / c); };
  if (!usable(scale.counts_per_force) || !usable(scale.counts_per_torque)) {
    FUZZ_CHECK(s == RdtStatus::kBadScale);
    FUZZ_CHECK(m.sequence == ~rec.rdt_sequence);  // untouched
    return;
  }
  FUZZ_CHECK(s == RdtStatus::kOk);
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    FUZZ_CHECK(m.wrench_S[i] == static_cast<double>(rec.counts[3 + u]) / scale.counts_per_torque);
    FUZZ_CHECK(m.wrench_S[3 + i] == static_cast<double>(rec.counts[u]) / scale.counts_per_force);
  }
  for (int i = 0; i < 6; ++i) FUZZ_CHECK(std::isfinite(m.wrench_S[i]));
  FUZZ_CHECK(m.sequence == rec.rdt_sequence);
  FUZZ_CHECK(m.saturated == (((rec.status >> 17) & 1U) != 0));
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_rdt) {
  dualarm::fuzz::ByteReader r(data, size);
  check_request(r);

  RdtScale scale;  // the default 1e6 / 1e6 unless the input asks for its own
  const std::uint8_t scale_mode = r.u8();
  if ((scale_mode & 1U) != 0) {
    scale.counts_per_force = r.f64();
    scale.counts_per_torque = r.f64();
  }
  RdtTrackerConfig config;
  if ((scale_mode & 2U) != 0) config.restart_threshold = r.u32();
  if ((scale_mode & 4U) != 0) config.stale_cycles = r.u8() % 16U;
  RdtSequenceTracker t(config);
  Model m;
  m.config = config;
  std::uint64_t fed = 0;

  for (int ops = 0; !r.empty() && ops < 4096; ++ops) {
    const std::uint8_t op = r.u8();
    if (op == 0xFF) {
      const bool expected = m.end_cycle();
      FUZZ_CHECK(t.end_cycle() == expected);
      FUZZ_CHECK(t.stale() == expected);
      continue;
    }
    if (op == 0xFE) {
      t.reset();
      m = Model{};
      m.config = config;
      fed = 0;
      continue;
    }
    const std::size_t len = (op & 0x80U) != 0 ? (op & 0x7FU) : kRdtRecordSize;
    const std::span<const std::uint8_t> dgram = r.bytes(len);
    check_sensor_side_request(dgram);
    RdtRecord rec;
    rec.rdt_sequence = 0xDEADBEEFU;
    const RdtStatus s = decode_rdt_record(dgram, rec);
    FUZZ_CHECK((s == RdtStatus::kOk) == (dgram.size() == kRdtRecordSize));
    if (s != RdtStatus::kOk) {
      FUZZ_CHECK(s == RdtStatus::kBadLength);
      FUZZ_CHECK(rec.rdt_sequence == 0xDEADBEEFU);  // untouched
      continue;
    }
    const std::uint8_t* p = dgram.data();
    FUZZ_CHECK(rec.rdt_sequence == be32(p) && rec.ft_sequence == be32(p + 4) && rec.status == be32(p + 8));
    for (std::size_t i = 0; i < 6; ++i) FUZZ_CHECK(rec.counts[i] == static_cast<std::int32_t>(be32(p + 12 + 4 * i)));
    std::array<std::uint8_t, kRdtRecordSize> again{};
    encode_rdt_record(rec, again);  // the sensor side writes the same bytes back
    FUZZ_CHECK(std::memcmp(again.data(), p, kRdtRecordSize) == 0);
    check_measurement(rec, scale);
    check_measurement(rec, RdtScale{});

    ++fed;
    const RdtSeqResult expected = m.on_record(rec.rdt_sequence);
    FUZZ_CHECK(t.on_record(rec.rdt_sequence) == expected);
    FUZZ_CHECK(t.received() == m.received && t.lost() == m.lost && t.out_of_order() == m.out_of_order &&
               t.restarts() == m.restarts && t.last_sequence() == m.last);
    FUZZ_CHECK(t.received() + t.out_of_order() == fed);
    FUZZ_CHECK(t.restarts() <= t.received());
  }
}
