// Skeleton stream datagrams (drivers/skeleton_protocol.hpp, docs/skeleton-stream.md): the input is
// one datagram.
//  - decode_skeleton never crashes and reports the first failure in the documented order, equal to
//    a reference check written here from the spec;
//  - a decoded datagram has a known joint set, the set's joint count, zero flags, finite values
//    and confidences in [0, 1], and encodes back to exactly the input bytes;
//  - every single-bit flip of an accepted datagram is rejected;
//  - its canonical mapping is finite with confidences in [0, 1], and that canonical frame goes
//    through every layout's inverse mapping, the encoder and the decoder again.
#include "fuzz_target.hpp"

#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

namespace {

using namespace dualarm::drivers;

std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
unsigned le16(const std::uint8_t* p) { return static_cast<unsigned>(p[0]) | (static_cast<unsigned>(p[1]) << 8); }

// The spec's validation order, independently of the decoder.
SkeletonStatus reference_status(std::span<const std::uint8_t> in) {
  if (in.size() < 36) return SkeletonStatus::kTooShort;
  const std::uint8_t* p = in.data();
  if (!(p[0] == 'D' && p[1] == 'A' && p[2] == 'S' && p[3] == 'K')) return SkeletonStatus::kBadMagic;
  if (le16(p + 4) != 1) return SkeletonStatus::kBadVersion;
  const unsigned set = le16(p + 6);
  static constexpr std::array<unsigned, 5> kCounts = {16, 25, 32, 33, 15};
  if (set >= kCounts.size()) return SkeletonStatus::kUnknownJointSet;
  const unsigned count = le16(p + 8);
  if (count != kCounts[set]) return SkeletonStatus::kCountMismatch;
  if (in.size() != 40 + 16 * static_cast<std::size_t>(count)) return SkeletonStatus::kSizeMismatch;
  if (le32(p + in.size() - 4) != crc32_iso_hdlc(in.first(in.size() - 4))) return SkeletonStatus::kBadChecksum;
  if (le16(p + 10) != 0) return SkeletonStatus::kReservedFlags;
  for (unsigned j = 0; j < 4 * count; ++j)
    if (!std::isfinite(std::bit_cast<float>(le32(p + 36 + 4 * j)))) return SkeletonStatus::kNonFinite;
  for (unsigned j = 0; j < count; ++j) {
    const float c = std::bit_cast<float>(le32(p + 36 + 16 * j + 12));
    if (!(c >= 0.0F && c <= 1.0F)) return SkeletonStatus::kBadConfidence;
  }
  return SkeletonStatus::kOk;
}

void check_canonical(const dualarm::control::SkeletonFrame& f) {
  for (std::size_t j = 0; j < f.p_KJ_K.size(); ++j) {
    FUZZ_CHECK(f.p_KJ_K[j].allFinite());
    FUZZ_CHECK(f.confidence[j] >= 0.0 && f.confidence[j] <= 1.0);
  }
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_skeleton) {
  const std::span<const std::uint8_t> in(data, size);
  SkeletonDatagram d;
  d.sequence = 0xDEADBEEFU;
  const SkeletonStatus s = decode_skeleton(in, d);
  FUZZ_CHECK(s == reference_status(in));
  if (s != SkeletonStatus::kOk) {
    FUZZ_CHECK(d.sequence == 0xDEADBEEFU);  // untouched
    return;
  }
  FUZZ_CHECK(skeleton_joint_count(d.joint_set) == d.joint_count && d.flags == 0);
  for (std::size_t i = 0; i < d.joint_count; ++i) {
    const SkeletonJointSample& j = d.joints[i];
    FUZZ_CHECK(std::isfinite(j.x) && std::isfinite(j.y) && std::isfinite(j.z));
    FUZZ_CHECK(j.confidence >= 0.0F && j.confidence <= 1.0F);
  }
  std::array<std::uint8_t, kSkeletonMaxDatagramSize> out{};
  std::size_t n = 0;
  FUZZ_CHECK(encode_skeleton(d, out, n) == SkeletonStatus::kOk);
  FUZZ_CHECK(n == size && std::memcmp(out.data(), data, size) == 0);

  std::vector<std::uint8_t> flipped(data, data + size);
  for (std::size_t bit = 0; bit < 8 * size; ++bit) {
    flipped[bit / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
    SkeletonDatagram e;
    FUZZ_CHECK(decode_skeleton(flipped, e) != SkeletonStatus::kOk);
    flipped[bit / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
  }

  dualarm::control::SkeletonFrame f;
  FUZZ_CHECK(skeleton_to_canonical(d, f));
  check_canonical(f);
  FUZZ_CHECK(f.sequence == d.sequence && f.body_id == d.body_id && f.t_capture_ns == d.capture_ns);
  for (int set = 0; set < kNumSkeletonJointSets; ++set) {
    SkeletonDatagram e;
    FUZZ_CHECK(canonical_to_skeleton(f, static_cast<SkeletonJointSet>(set), e));
    e.send_ns = d.send_ns;
    // Finite doubles can overflow f32: the encoder must refuse those (kNonFinite), nothing else.
    std::size_t m = 0;
    const SkeletonStatus es = encode_skeleton(e, out, m);
    if (es != SkeletonStatus::kOk) {
      FUZZ_CHECK(es == SkeletonStatus::kNonFinite);
      continue;
    }
    SkeletonDatagram g;
    FUZZ_CHECK(decode_skeleton(std::span<const std::uint8_t>(out.data(), m), g) == SkeletonStatus::kOk);
    dualarm::control::SkeletonFrame h;
    FUZZ_CHECK(skeleton_to_canonical(g, h));
    check_canonical(h);
  }
}
