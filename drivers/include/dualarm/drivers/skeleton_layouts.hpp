#pragma once
/// @file The tracker layouts and their mapping onto dualarm's canonical 16-joint set
/// (control::SkeletonJoint). docs/skeleton-stream.md lists every table with the source layout's
/// joint names and indices. A canonical joint is either one source joint, or the mean of two
/// (e.g. MediaPipe's neck = midpoint of the shoulders), confidence = the minimum of the two.
/// The inverse (canonical -> layout, for senders and the simulator) fills each layout joint with
/// the mean of up to four canonical joints (e.g. Kinect v2's SpineBase = mean of the hips).

#include <dualarm/control/skeleton.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <array>
#include <cstdint>
#include <string_view>

namespace dualarm::drivers {

/// Where one canonical joint comes from in a layout: the mean of source joints a and b (a == b:
/// one joint). Confidence = min(conf[a], conf[b]).
struct CanonicalSource {
  std::uint8_t a = 0;
  std::uint8_t b = 0;
};
using CanonicalMap = std::array<CanonicalSource, control::kNumSkeletonJoints>;

/// How one layout joint is synthesized from the canonical set: the mean of canonical joints
/// j[0..3] (repeat an index to weight it), confidence = the minimum over them.
struct LayoutSource {
  std::array<control::SkeletonJoint, 4> j{};
};

/// @return the canonical map of `set` (identity for kCanonical). @pre `set` is known.
[[nodiscard]] const CanonicalMap& canonical_map(SkeletonJointSet set) noexcept;

/// @return how joint `index` of `set` is synthesized from the canonical set. @pre index <
/// skeleton_joint_count(set).
[[nodiscard]] const LayoutSource& layout_source(SkeletonJointSet set, std::size_t index) noexcept;

/// @return the layout's own name of joint `index` ("SpineBase", "K4ABT_JOINT_PELVIS",
/// "left_shoulder", "JOINT_HEAD", ...), "" when out of range.
[[nodiscard]] std::string_view layout_joint_name(SkeletonJointSet set, std::size_t index) noexcept;

/// Maps a decoded datagram onto the canonical set: positions and confidences by canonical_map();
/// sequence and body_id copied; t_capture_ns = d.capture_ns (the caller shifts it to its clock).
/// @return false if d.joint_set is unknown or d.joint_count does not match (out unchanged).
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] bool skeleton_to_canonical(const SkeletonDatagram& d, control::SkeletonFrame& out) noexcept;

/// The inverse, for senders: fills d.joints[0, count) of `set` by layout_source(), d.joint_set,
/// d.joint_count, sequence, body_id and capture_ns = f.t_capture_ns (send_ns and flags untouched).
/// Values are rounded to f32, confidences clamped to [0, 1]. @return false for an unknown set.
/// @note Real-time safe: no allocation, no locks, no throw.
[[nodiscard]] bool canonical_to_skeleton(const control::SkeletonFrame& f, SkeletonJointSet set,
                                         SkeletonDatagram& d) noexcept;

}  // namespace dualarm::drivers
