#pragma once
/// @file Tag layouts of the objects (control/tag_layout.hpp has the data and the frames): the
/// built-in layouts of the Table I objects and the tag-layout file format (docs/vision.md, example
/// config/tags/cardboard_box.yaml). Start-up only: everything here allocates and may throw.

#include <dualarm/config/load_error.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/tag_layout.hpp>

#include <optional>
#include <string>

namespace dualarm::config {

/// A plane frame from a point, an outward normal and an "up" direction (projected onto the
/// plane; y_P): z_P = n, y_P = up - (up . n) n normalised, x_P = y_P x z_P.
/// @pre |n| = 1, up not parallel to n.
[[nodiscard]] control::Transform plane_frame(const control::Vector3d& p_OP_O, const control::Vector3d& n_O,
                                             const control::Vector3d& up_O);

/// The default layout on an object's two contacts (as in Fig. 6): on each contact plane (up =
/// z_O) a target tag of `target_size_m` at the contact point and four support tags of
/// `support_size_m` around it at (+-offset, +-offset); ids first_id.. on the left plane and
/// first_id + 10.. on the right. The sheet is 2 offset + support size + margins wide.
[[nodiscard]] control::TagLayout default_tag_layout(const ObjectParams& object, int first_id = 0,
                                                    double target_size_m = 0.05, double support_size_m = 0.035,
                                                    double offset_m = 0.06);

/// The layout of a built-in object (built_in_object_names()): default_tag_layout() of it.
/// config/tags/<name>.yaml holds the same layout as a file. @throws std::invalid_argument.
[[nodiscard]] control::TagLayout built_in_tag_layout(const std::string& object_name);

/// Checks a layout: a known family name is not checked here (vision does); at least one plane;
/// proper plane rotations; sizes > 0; finite numbers; ids >= 0 and unique within the layout;
/// every tag (with its white margin of one cell) inside its sheet; half extents > 0; albedo in
/// (0, 1]. @return the first error (field as in the file format) or nothing.
[[nodiscard]] std::optional<control::ConfigError> validate(const control::TagLayout& layout);

/// Reads and validates a tag-layout file. Unknown or duplicate keys are errors.
/// @throws ConfigLoadError (a std::runtime_error) "<file>: <field>: <reason> (line N)".
[[nodiscard]] control::TagLayout load_tag_layout_file(const std::string& path);

/// As load_tag_layout_file() on the file's text.
[[nodiscard]] control::TagLayout parse_tag_layout_yaml(const std::string& text,
                                                       const std::string& file_name_for_errors);

/// The layout in the file format (numbers round-trip exactly).
[[nodiscard]] std::string tag_layout_to_yaml(const control::TagLayout& layout);

}  // namespace dualarm::config
