#pragma once
/// @file The skeleton seam: what the gesture recogniser sees of the operator. A body tracker's
/// frame, reduced to dualarm's canonical joint set. The UDP skeleton driver (drivers/) and the
/// simulated operator (hostsim/) produce it; the gesture recogniser and the teleoperation mapping
/// (vision/) consume it. Frames: K is the tracker's frame (its camera), positions p_KJ_K in metres.

#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <cstdint>
#include <string_view>

namespace dualarm::control {

/// The canonical joint set. Every tracker layout maps onto it (docs/operator.md has the tables).
enum class SkeletonJoint : std::uint8_t {
  kHead = 0,
  kNeck,
  kShoulderLeft,
  kShoulderRight,
  kElbowLeft,
  kElbowRight,
  kWristLeft,
  kWristRight,
  kHandLeft,
  kHandRight,
  kHipLeft,
  kHipRight,
  kKneeLeft,
  kKneeRight,
  kAnkleLeft,
  kAnkleRight,
};
inline constexpr int kNumSkeletonJoints = 16;

/// @return the joint's snake_case name ("hand_left"), as used in YAML scripts and the wire docs.
[[nodiscard]] constexpr std::string_view skeleton_joint_name(SkeletonJoint j) noexcept {
  constexpr std::array<std::string_view, kNumSkeletonJoints> kNames = {
      "head",       "neck",        "shoulder_left", "shoulder_right", "elbow_left", "elbow_right",
      "wrist_left", "wrist_right", "hand_left",     "hand_right",     "hip_left",   "hip_right",
      "knee_left",  "knee_right",  "ankle_left",    "ankle_right"};
  return kNames[static_cast<std::size_t>(j)];
}

/// One tracker frame of one body. Plain data (trivially copyable), fixed size.
struct SkeletonFrame {
  std::array<Vector3d, kNumSkeletonJoints> p_KJ_K{};    ///< joint positions in the tracker frame [m]
  std::array<double, kNumSkeletonJoints> confidence{};  ///< per joint, [0, 1]; 0 = not tracked
  std::int64_t t_capture_ns = 0;                        ///< capture time on the consumer's monotonic clock [ns]
  std::uint32_t sequence = 0;                           ///< tracker frame sequence
  std::uint32_t body_id = 0;                            ///< the tracker's id of the body

  [[nodiscard]] const Vector3d& p(SkeletonJoint j) const noexcept { return p_KJ_K[static_cast<std::size_t>(j)]; }
  [[nodiscard]] double c(SkeletonJoint j) const noexcept { return confidence[static_cast<std::size_t>(j)]; }
};

/// The operator's tracker. Non-blocking: each read returns the newest frame.
class SkeletonSource {
 public:
  virtual ~SkeletonSource() = default;
  /// Newest frame since the last read; kNoData when none arrived (`out` unchanged), kLost when
  /// the stream has been silent (or only stale) for longer than the source's timeout.
  /// @note Real-time safe: no allocation, no locks, no throw.
  [[nodiscard]] virtual LinkStatus read(SkeletonFrame& out) noexcept = 0;
};

}  // namespace dualarm::control
