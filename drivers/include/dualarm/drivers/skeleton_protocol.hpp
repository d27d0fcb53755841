#pragma once
/// @file The skeleton stream wire format: one UDP datagram per body-tracker frame, from a tracker
/// bridge (Kinect v2, Azure Kinect, MediaPipe Pose, OpenNI/NiTE, or dualarm's canonical set) to
/// the controller. docs/skeleton-stream.md is the normative description; this header implements
/// it. Every function here is pure: it reads and writes caller-provided bytes only.
///
/// Datagram layout (all fields little-endian, no padding):
///   header [0,36)  magic u32 = 0x4B534144 ("DASK" on the wire), version u16 = 1,
///                  joint_set u16 (SkeletonJointSet), joint_count u16 (= the set's size),
///                  flags u16 (reserved, 0), sequence u32, body_id u32,
///                  capture_ns i64 (sender's monotonic clock), send_ns i64 (sender's clock)
///   joints [36, 36 + 16 N)  N x {x, y, z, confidence} f32: metres in the tracker frame K
///                  (right-handed, y up, z from the camera into the scene), confidence in [0, 1]
///   crc32  [36 + 16 N, 40 + 16 N)  CRC-32/ISO-HDLC (crc32_iso_hdlc) over all preceding bytes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace dualarm::drivers {

inline constexpr std::uint32_t kSkeletonMagic = 0x4B534144U;  ///< bytes 'D','A','S','K'
inline constexpr std::uint16_t kSkeletonVersion = 1;
inline constexpr std::size_t kSkeletonHeaderSize = 36;
inline constexpr std::size_t kSkeletonJointSize = 16;  ///< 4 x f32 per joint
inline constexpr std::size_t kSkeletonCrcSize = 4;
inline constexpr std::size_t kSkeletonMaxJoints = 33;  ///< the largest layout (MediaPipe Pose)

/// The tracker layout a datagram's joints are in (docs/skeleton-stream.md has each table).
enum class SkeletonJointSet : std::uint16_t {
  kCanonical = 0,      ///< control::SkeletonJoint, 16 joints
  kKinectV2 = 1,       ///< Kinect for Windows SDK 2.0 JointType, 25 joints
  kAzureKinect = 2,    ///< Azure Kinect Body Tracking SDK k4abt_joint_id_t, 32 joints
  kMediaPipePose = 3,  ///< MediaPipe Pose (BlazePose) landmarks, 33 joints
  kOpenNiNite = 4,     ///< OpenNI 2 / NiTE 2 nite::JointType, 15 joints
};
inline constexpr int kNumSkeletonJointSets = 5;

/// @return the number of joints of `set`, 0 for an unknown value.
[[nodiscard]] constexpr std::size_t skeleton_joint_count(SkeletonJointSet set) noexcept {
  switch (set) {
    case SkeletonJointSet::kCanonical: return 16;
    case SkeletonJointSet::kKinectV2: return 25;
    case SkeletonJointSet::kAzureKinect: return 32;
    case SkeletonJointSet::kMediaPipePose: return 33;
    case SkeletonJointSet::kOpenNiNite: return 15;
  }
  return 0;
}

constexpr const char* to_string(SkeletonJointSet s) noexcept {
  switch (s) {
    case SkeletonJointSet::kCanonical: return "canonical";
    case SkeletonJointSet::kKinectV2: return "kinect_v2";
    case SkeletonJointSet::kAzureKinect: return "azure_kinect";
    case SkeletonJointSet::kMediaPipePose: return "mediapipe_pose";
    case SkeletonJointSet::kOpenNiNite: return "openni_nite";
  }
  return "unknown";
}

/// @return the datagram size for `joint_count` joints: 40 + 16 joint_count bytes.
[[nodiscard]] constexpr std::size_t skeleton_datagram_size(std::size_t joint_count) noexcept {
  return kSkeletonHeaderSize + kSkeletonJointSize * joint_count + kSkeletonCrcSize;
}
inline constexpr std::size_t kSkeletonMaxDatagramSize = skeleton_datagram_size(kSkeletonMaxJoints);

/// Result of an encode or decode. Never thrown. The decoder checks in this order and reports the
/// first failure: size >= header, magic, version, joint set, joint count, size, checksum, reserved
/// flags, finite values, confidence range.
enum class SkeletonStatus : std::uint8_t {
  kOk = 0,
  kTooShort,         ///< decode: fewer bytes than the header; encode: buffer smaller than the datagram
  kBadMagic,         ///< magic != kSkeletonMagic
  kBadVersion,       ///< version != kSkeletonVersion
  kUnknownJointSet,  ///< joint_set is not a SkeletonJointSet
  kCountMismatch,    ///< joint_count != skeleton_joint_count(joint_set)
  kSizeMismatch,     ///< datagram size != skeleton_datagram_size(joint_count)
  kBadChecksum,      ///< CRC-32 mismatch
  kReservedFlags,    ///< flags != 0
  kNonFinite,        ///< NaN or Inf in a coordinate or confidence
  kBadConfidence,    ///< a confidence outside [0, 1]
};
inline constexpr int kNumSkeletonStatus = 11;

constexpr const char* to_string(SkeletonStatus s) noexcept {
  switch (s) {
    case SkeletonStatus::kOk: return "ok";
    case SkeletonStatus::kTooShort: return "too_short";
    case SkeletonStatus::kBadMagic: return "bad_magic";
    case SkeletonStatus::kBadVersion: return "bad_version";
    case SkeletonStatus::kUnknownJointSet: return "unknown_joint_set";
    case SkeletonStatus::kCountMismatch: return "count_mismatch";
    case SkeletonStatus::kSizeMismatch: return "size_mismatch";
    case SkeletonStatus::kBadChecksum: return "bad_checksum";
    case SkeletonStatus::kReservedFlags: return "reserved_flags";
    case SkeletonStatus::kNonFinite: return "non_finite";
    case SkeletonStatus::kBadConfidence: return "bad_confidence";
  }
  return "unknown";
}

/// One joint on the wire.
struct SkeletonJointSample {
  float x = 0.0F;           ///< [m], tracker frame K
  float y = 0.0F;           ///< [m]
  float z = 0.0F;           ///< [m]
  float confidence = 0.0F;  ///< [0, 1]; 0 = not tracked
};

/// One datagram's content, in the layout of `joint_set` (joints[0, joint_count) used; the rest
/// are ignored by encode and zeroed by decode). Plain data, fixed size.
struct SkeletonDatagram {
  SkeletonJointSet joint_set = SkeletonJointSet::kCanonical;
  std::uint16_t joint_count = 16;
  std::uint16_t flags = 0;      ///< reserved, 0
  std::uint32_t sequence = 0;   ///< tracker frame sequence, +1 per frame (wraps)
  std::uint32_t body_id = 0;    ///< the tracker's id of the body
  std::int64_t capture_ns = 0;  ///< capture time, sender's monotonic clock [ns]
  std::int64_t send_ns = 0;     ///< send time, sender's monotonic clock [ns]
  std::array<SkeletonJointSample, kSkeletonMaxJoints> joints{};
};

/// Writes `d` into out[0, size). @return kTooShort if `out` is too small; kUnknownJointSet,
/// kCountMismatch, kReservedFlags, kNonFinite or kBadConfidence if `d` is invalid (size = 0 then).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] SkeletonStatus encode_skeleton(const SkeletonDatagram& d, std::span<std::uint8_t> out,
                                             std::size_t& size) noexcept;

/// Parses one datagram (its exact bytes). `out` is written only on kOk.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] SkeletonStatus decode_skeleton(std::span<const std::uint8_t> in, SkeletonDatagram& out) noexcept;

}  // namespace dualarm::drivers
