#include <dualarm/drivers/detail/bytes.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <bit>
#include <cmath>

namespace dualarm::drivers {

namespace {

using detail::load_le16;
using detail::load_le32;
using detail::load_le64;
using detail::store_le16;
using detail::store_le32;
using detail::store_le64;

bool known_set(std::uint16_t v) noexcept { return v < kNumSkeletonJointSets; }

float load_f32(const std::uint8_t* p) noexcept { return std::bit_cast<float>(load_le32(p)); }
void store_f32(std::uint8_t* p, float v) noexcept { store_le32(p, std::bit_cast<std::uint32_t>(v)); }

// Values check shared by encode and decode: finite first (over all joints), then the range.
SkeletonStatus check_joints(const SkeletonDatagram& d) noexcept {
  for (std::size_t i = 0; i < d.joint_count; ++i) {
    const SkeletonJointSample& j = d.joints[i];
    if (!std::isfinite(j.x) || !std::isfinite(j.y) || !std::isfinite(j.z) || !std::isfinite(j.confidence))
      return SkeletonStatus::kNonFinite;
  }
  for (std::size_t i = 0; i < d.joint_count; ++i) {
    const float c = d.joints[i].confidence;
    if (!(c >= 0.0F && c <= 1.0F)) return SkeletonStatus::kBadConfidence;
  }
  return SkeletonStatus::kOk;
}

}  // namespace

SkeletonStatus encode_skeleton(const SkeletonDatagram& d, std::span<std::uint8_t> out, std::size_t& size) noexcept {
  size = 0;
  if (!known_set(static_cast<std::uint16_t>(d.joint_set))) return SkeletonStatus::kUnknownJointSet;
  if (d.joint_count != skeleton_joint_count(d.joint_set)) return SkeletonStatus::kCountMismatch;
  if (d.flags != 0) return SkeletonStatus::kReservedFlags;
  if (const SkeletonStatus s = check_joints(d); s != SkeletonStatus::kOk) return s;
  const std::size_t n = skeleton_datagram_size(d.joint_count);
  if (out.size() < n) return SkeletonStatus::kTooShort;
  std::uint8_t* p = out.data();
  store_le32(p + 0, kSkeletonMagic);
  store_le16(p + 4, kSkeletonVersion);
  store_le16(p + 6, static_cast<std::uint16_t>(d.joint_set));
  store_le16(p + 8, d.joint_count);
  store_le16(p + 10, d.flags);
  store_le32(p + 12, d.sequence);
  store_le32(p + 16, d.body_id);
  store_le64(p + 20, static_cast<std::uint64_t>(d.capture_ns));
  store_le64(p + 28, static_cast<std::uint64_t>(d.send_ns));
  for (std::size_t i = 0; i < d.joint_count; ++i) {
    std::uint8_t* q = p + kSkeletonHeaderSize + kSkeletonJointSize * i;
    store_f32(q + 0, d.joints[i].x);
    store_f32(q + 4, d.joints[i].y);
    store_f32(q + 8, d.joints[i].z);
    store_f32(q + 12, d.joints[i].confidence);
  }
  store_le32(p + n - kSkeletonCrcSize, crc32_iso_hdlc(std::span<const std::uint8_t>(p, n - kSkeletonCrcSize)));
  size = n;
  return SkeletonStatus::kOk;
}

SkeletonStatus decode_skeleton(std::span<const std::uint8_t> in, SkeletonDatagram& out) noexcept {
  if (in.size() < kSkeletonHeaderSize) return SkeletonStatus::kTooShort;
  const std::uint8_t* p = in.data();
  if (load_le32(p) != kSkeletonMagic) return SkeletonStatus::kBadMagic;
  if (load_le16(p + 4) != kSkeletonVersion) return SkeletonStatus::kBadVersion;
  const std::uint16_t set = load_le16(p + 6);
  if (!known_set(set)) return SkeletonStatus::kUnknownJointSet;
  const std::uint16_t count = load_le16(p + 8);
  if (count != skeleton_joint_count(static_cast<SkeletonJointSet>(set))) return SkeletonStatus::kCountMismatch;
  const std::size_t n = skeleton_datagram_size(count);
  if (in.size() != n) return SkeletonStatus::kSizeMismatch;
  if (load_le32(p + n - kSkeletonCrcSize) != crc32_iso_hdlc(in.first(n - kSkeletonCrcSize)))
    return SkeletonStatus::kBadChecksum;
  SkeletonDatagram d;
  d.joint_set = static_cast<SkeletonJointSet>(set);
  d.joint_count = count;
  d.flags = load_le16(p + 10);
  if (d.flags != 0) return SkeletonStatus::kReservedFlags;
  d.sequence = load_le32(p + 12);
  d.body_id = load_le32(p + 16);
  d.capture_ns = static_cast<std::int64_t>(load_le64(p + 20));
  d.send_ns = static_cast<std::int64_t>(load_le64(p + 28));
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* q = p + kSkeletonHeaderSize + kSkeletonJointSize * i;
    d.joints[i] = {load_f32(q + 0), load_f32(q + 4), load_f32(q + 8), load_f32(q + 12)};
  }
  if (const SkeletonStatus s = check_joints(d); s != SkeletonStatus::kOk) return s;
  out = d;
  return SkeletonStatus::kOk;
}

}  // namespace dualarm::drivers
