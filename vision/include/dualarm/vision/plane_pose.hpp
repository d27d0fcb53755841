#pragma once
/// @file Tag poses and the contact-plane estimate (paper Sec. V.A, Fig. 6).
///
/// 1. Each tag alone: both planar solutions X_CG of IPPE (OpenCV solvePnPGeneric,
///    SOLVEPNP_IPPE_SQUARE), sorted by reprojection error. One image of a planar square does not
///    fix the sign of the tilt: the two solutions mirror the plane about the line of sight, and at
///    small tilts or long range either may fit better.
/// 2. The vote (the paper's method): every solution of every accepted tag of a plane proposes a
///    plane normal n_C = R_CG z. A tag agrees with a proposal when one of its two solutions lies
///    within `agree_angle_rad` of it. The proposal with the most agreeing tags wins (ties: the
///    smaller sum of the agreeing solutions' reprojection errors); its agreeing tags are the voters
///    and each keeps the solution nearer to it.
/// 3. Refinement (beyond the paper): a Levenberg-Marquardt pose X_CP from the 4 corners of every
///    voter together (OpenCV SOLVEPNP_ITERATIVE), started from the voters' mean pose and from the
///    mean of their other solutions (the mirror); the lowest corner error wins, and only if it is
///    lower than the voted pose's. Several tags spread over the plane leave the joint fit without
///    the two-fold ambiguity of a single tag, so where the vote was close (nearly fronto-parallel
///    views, both normals within the noise) the joint fit decides.
/// 4. Confidence in [0, 1] = (voters / accepted tags) * min(1, voters / 3) / (1 + rms_px^2), where
///    rms_px is the corner reprojection RMS of the final pose over the voters' corners [px].
///
/// Frames (control/tag_layout.hpp): C camera, P tag plane, G tag, O object, B base, F flange.
/// Not real-time: allocates (OpenCV). Runs on the pipeline threads.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/control/types.hpp>
#include <dualarm/vision/detector.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace dualarm::vision {

/// Largest number of tags on one plane that an estimate reports.
inline constexpr std::size_t kMaxTagsPerPlane = 16;

/// Both planar solutions of one tag, best first.
struct TagPose {
  int id = -1;
  int num_solutions = 0;                        ///< 0 (failed), 1 or 2
  std::array<control::Transform, 2> X_CG{};     ///< tag in the camera frame
  std::array<double, 2> reprojection_rms_px{};  ///< corner RMS of each [px]
};

/// Both IPPE solutions of a square tag of edge `size_m` [m] seen as `det`.
/// @return false (num_solutions = 0) when OpenCV finds none.
bool solve_tag_pose(const TagDetection& det, double size_m, const control::CameraIntrinsics& K, TagPose& out);

struct VoteParams {
  double agree_angle_rad = 0.2;  ///< normals closer than this agree (~11.5 deg)
  bool refine = true;            ///< step 3
};

/// One tag of the plane as the estimate saw it.
struct PlaneTagVote {
  int id = -1;
  int layout_index = -1;  ///< 0 target, 1.. supports (control::TagPlane::tag())
  TagPose pose;
  bool voted = false;  ///< agreed with the winning normal
  int chosen = -1;     ///< which solution agreed (0 best, 1 second), -1 when not voted
  /// Angle between the tag's best solution's normal and the final plane normal [rad]; > the agree
  /// angle means the best single-tag solution is the flipped one.
  double best_solution_angle_rad = 0.0;
};

/// The pose of one tag plane from one image.
struct PlaneEstimate {
  bool valid = false;
  int plane_index = -1;
  control::Transform X_CP;         ///< final plane pose (refined when refinement was kept)
  control::Transform X_CP_voted;   ///< the voters' mean pose before refinement
  control::Transform X_CG_target;  ///< the target tag's pose, X_CP * X_PG(target)
  bool refined = false;
  int num_accepted = 0;  ///< accepted detections of this plane's ids
  int num_votes = 0;
  double rms_px = 0.0;
  double confidence = 0.0;
  std::array<PlaneTagVote, kMaxTagsPerPlane> tags{};
  std::size_t num_tags = 0;    ///< entries used in `tags`
  std::int64_t t_ns = 0;       ///< capture time of the frame [ns]
  std::uint32_t sequence = 0;  ///< frame sequence
};

/// Estimates plane `plane` (index `plane_index` of its layout) from the accepted detections among
/// `detections` whose ids belong to it (duplicates of an id: the one with the larger decision
/// margin). valid = false when none of its tags was accepted.
[[nodiscard]] PlaneEstimate estimate_plane(const control::TagPlane& plane, int plane_index,
                                           std::span<const TagDetection> detections, const control::CameraIntrinsics& K,
                                           const VoteParams& params = {});

/// Angle between the plane normals (z axes) of two poses [rad]. @note Real-time safe.
[[nodiscard]] double normal_angle_rad(const control::Matrix3d& R_CA, const control::Matrix3d& R_CB) noexcept;

/// Rotation angle of R_A^T R_B [rad]. @note Real-time safe.
[[nodiscard]] double rotation_angle_rad(const control::Matrix3d& R_A, const control::Matrix3d& R_B) noexcept;

/// The paper's H_OT: the target tag in the base frame at capture time, X_BG = X_BF X_FC X_CG, with
/// X_BF the flange pose from forward kinematics at the frame's capture time. @note Real-time safe.
[[nodiscard]] inline control::Transform target_in_base(const control::Transform& X_BF_capture,
                                                       const control::Transform& X_FC,
                                                       const control::Transform& X_CG) noexcept {
  return X_BF_capture * X_FC * X_CG;
}

/// The object in the base frame from a plane estimate: X_BO = X_BF X_FC X_CP X_OP^-1.
/// @note Real-time safe.
[[nodiscard]] inline control::Transform object_in_base(const control::Transform& X_BF_capture,
                                                       const control::Transform& X_FC, const control::Transform& X_CP,
                                                       const control::Transform& X_OP) noexcept {
  return X_BF_capture * X_FC * X_CP * X_OP.inverse();
}

}  // namespace dualarm::vision
