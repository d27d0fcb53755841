#pragma once
/// @file Where the fiducial tags sit on an object (paper Sec. V.A, Fig. 6): each contact plane
/// carries one target tag and support tags around it. Plain data shared by the renderer (hostsim/)
/// and the pipeline (vision/); files are read by config::load_tag_layout_file().
///
/// Frames: O object; P a tag plane (origin on the plane, z_P the plane's outward normal, x_P and
/// y_P in the plane); G one tag (origin at the tag's centre, x_G to the right of the printed tag,
/// y_G toward its top row, z_G = z_P out of the surface). A tag's size is the edge of its black
/// square (libapriltag's "tag size"), not of the white margin around it.
///
/// Corner k of a tag (the order libapriltag reports them) is at p_GK_G = s/2 (-1,-1), (1,-1),
/// (1,1), (-1,1) for k = 0..3: bottom-left, bottom-right, top-right, top-left of the upright tag.

#include <dualarm/control/types.hpp>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace dualarm::control {

/// One printed tag on a plane.
struct TagSpec {
  int id = 0;                                        ///< tag id in the layout's family
  double size_m = 0.05;                              ///< edge of the black square [m], > 0
  Eigen::Vector2d p_PG_P = Eigen::Vector2d::Zero();  ///< centre on the plane, (x_P, y_P) [m]
  double yaw_rad = 0.0;                              ///< rotation of x_G from x_P about z_P [rad]

  /// X_PG: the tag frame in the plane frame.
  [[nodiscard]] Transform X_PG() const noexcept {
    return {Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ()).toRotationMatrix(), Vector3d(p_PG_P.x(), p_PG_P.y(), 0.0)};
  }
  /// Corner k (0..3, order in the file comment) in the tag frame [m].
  [[nodiscard]] Vector3d corner_G(int k) const noexcept {
    constexpr std::array<double, 4> sx{-1.0, 1.0, 1.0, -1.0};
    constexpr std::array<double, 4> sy{-1.0, -1.0, 1.0, 1.0};
    const auto i = static_cast<std::size_t>(k);
    return {0.5 * size_m * sx[i], 0.5 * size_m * sy[i], 0.0};
  }
};

/// One contact plane with its tags.
struct TagPlane {
  std::string name;                         ///< e.g. "left" (the left pad's contact)
  int contact = -1;                         ///< index into ObjectParams::contacts, or -1 for none
  Transform X_OP;                           ///< plane frame in the object frame
  Eigen::Vector2d half_extent_m{0.1, 0.1};  ///< the printed sheet: |x_P|, |y_P| <= these [m]
  double albedo = 0.85;                     ///< reflectance of the sheet (white = 1) for the renderer
  TagSpec target;                           ///< the tag that marks the contact point
  std::vector<TagSpec> support;             ///< support tags around it (for the majority vote)

  /// Number of tags (target + supports).
  [[nodiscard]] std::size_t num_tags() const noexcept { return 1 + support.size(); }
  /// Tag i: 0 is the target, 1.. the supports.
  [[nodiscard]] const TagSpec& tag(std::size_t i) const noexcept { return i == 0 ? target : support[i - 1]; }
};

/// The tags of one object.
struct TagLayout {
  std::string object;               ///< the object's name
  std::string family = "tag36h11";  ///< libapriltag family of every tag
  std::vector<TagPlane> planes;
};

}  // namespace dualarm::control
