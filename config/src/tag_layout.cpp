// Tag layouts: the built-ins and the file format (tag_layout.hpp, docs/vision.md).
#include <dualarm/config/tag_layout.hpp>

#include <dualarm/config/yaml_fields.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace dualarm::config {

using control::TagLayout;
using control::TagPlane;
using control::TagSpec;
using control::Transform;
using control::Vector3d;

namespace {

// The YAML field reader of every dualarm file format (config/yaml_fields.hpp).
using yaml::child;
using yaml::element;
using yaml::format_number;
using yaml::format_vector;
using yaml::format_vector2;
using yaml::Parser;

// The printed tag with its white margin: for tag36h11 the margin is one cell of the 8 across the
// black square, so the printed square is 10/8 of the tag size.
constexpr double kPrintedOverTagSize = 10.0 / 8.0;

// {id, size_m, center_m, yaw_deg}: a tag on its plane.
TagSpec tag(const Parser& ps, const YAML::Node& node, const std::string& path) {
  ps.expect_map(node, path, {"id", "size_m", "center_m", "yaw_deg"});
  TagSpec t;
  t.id = ps.whole_number(ps.require(node, path, "id"), child(path, "id"));
  t.size_m = ps.number(ps.require(node, path, "size_m"), child(path, "size_m"));
  t.p_PG_P = ps.vector2(ps.require(node, path, "center_m"), child(path, "center_m"));
  if (node["yaw_deg"]) t.yaw_rad = ps.number(node["yaw_deg"], child(path, "yaw_deg")) * M_PI / 180.0;
  return t;
}

std::string tag_to_yaml(const TagSpec& t) {
  std::string s = "{id: ";
  s.append(std::to_string(t.id))
      .append(", size_m: ")
      .append(format_number(t.size_m))
      .append(", center_m: ")
      .append(format_vector2(t.p_PG_P));
  if (t.yaw_rad != 0.0) s.append(", yaw_deg: ").append(format_number(t.yaw_rad * 180.0 / M_PI));
  s.append("}");
  return s;
}

}  // namespace

Transform plane_frame(const Vector3d& p_OP_O, const Vector3d& n_O, const Vector3d& up_O) {
  const Vector3d z = n_O.normalized();
  const Vector3d y = (up_O - up_O.dot(z) * z).normalized();
  const Vector3d x = y.cross(z);
  Transform X;
  X.R.col(0) = x;
  X.R.col(1) = y;
  X.R.col(2) = z;
  X.p = p_OP_O;
  return X;
}

TagLayout default_tag_layout(const ObjectParams& object, int first_id, double target_size_m, double support_size_m,
                             double offset_m) {
  TagLayout layout;
  layout.object = object.name;
  const std::array<const char*, 2> names{"left", "right"};
  for (std::size_t c = 0; c < 2; ++c) {
    TagPlane plane;
    plane.name = names[c];
    plane.contact = static_cast<int>(c);
    plane.X_OP = plane_frame(object.contacts[c].p_O, object.contacts[c].n_O, Vector3d::UnitZ());
    const int id0 = first_id + 10 * static_cast<int>(c);
    plane.target = TagSpec{id0, target_size_m, Eigen::Vector2d::Zero(), 0.0};
    const std::array<Eigen::Vector2d, 4> at{Eigen::Vector2d(-offset_m, offset_m), Eigen::Vector2d(offset_m, offset_m),
                                            Eigen::Vector2d(offset_m, -offset_m),
                                            Eigen::Vector2d(-offset_m, -offset_m)};
    for (std::size_t k = 0; k < 4; ++k)
      plane.support.push_back(TagSpec{id0 + 1 + static_cast<int>(k), support_size_m, at[k], 0.0});
    const double half = offset_m + 0.04;  // the supports and their margins, plus ~2 cm of paper
    plane.half_extent_m = {half, half};
    layout.planes.push_back(plane);
  }
  return layout;
}

TagLayout built_in_tag_layout(const std::string& object_name) {
  return default_tag_layout(built_in_object(object_name));
}

std::optional<control::ConfigError> validate(const TagLayout& layout) {
  if (layout.object.empty()) return control::ConfigError{"object", "must not be empty"};
  if (layout.family.empty()) return control::ConfigError{"family", "must not be empty"};
  if (layout.planes.empty()) return control::ConfigError{"planes", "at least one plane"};
  std::vector<int> ids;
  for (std::size_t i = 0; i < layout.planes.size(); ++i) {
    const TagPlane& p = layout.planes[i];
    const std::string base = element("planes", i);
    if (p.name.empty()) return control::ConfigError{child(base, "name"), "must not be empty"};
    const control::Matrix3d& R = p.X_OP.R;
    if (!R.allFinite() || !p.X_OP.p.allFinite() || (R.transpose() * R - control::Matrix3d::Identity()).norm() > 1e-6 ||
        std::abs(R.determinant() - 1.0) > 1e-6)
      return control::ConfigError{child(base, "normal"), "normal and up must give a proper rotation"};
    if (!(p.half_extent_m.x() > 0.0) || !(p.half_extent_m.y() > 0.0))
      return control::ConfigError{child(base, "half_extent_m"), "must be > 0"};
    if (!(p.albedo > 0.0 && p.albedo <= 1.0)) return control::ConfigError{child(base, "albedo"), "must be in (0, 1]"};
    for (std::size_t k = 0; k < p.num_tags(); ++k) {
      const TagSpec& t = p.tag(k);
      const std::string tb = k == 0 ? child(base, "target") : element(child(base, "support"), k - 1);
      if (!(t.size_m > 0.0) || !std::isfinite(t.size_m))
        return control::ConfigError{child(tb, "size_m"), "must be > 0"};
      if (t.id < 0) return control::ConfigError{child(tb, "id"), "must be >= 0"};
      if (std::find(ids.begin(), ids.end(), t.id) != ids.end())
        return control::ConfigError{child(tb, "id"), "id " + std::to_string(t.id) + " used twice"};
      ids.push_back(t.id);
      // The printed square (tag + white margin), whatever its yaw, must lie on the sheet.
      const double r = 0.5 * kPrintedOverTagSize * t.size_m * std::sqrt(2.0);
      if (std::abs(t.p_PG_P.x()) + r > p.half_extent_m.x() + 1e-12 ||
          std::abs(t.p_PG_P.y()) + r > p.half_extent_m.y() + 1e-12)
        return control::ConfigError{child(tb, "center_m"),
                                    "the tag and its margin must lie on the sheet (half_extent_m)"};
      for (std::size_t j = 0; j < k; ++j) {
        const TagSpec& o = p.tag(j);
        const double ro = 0.5 * kPrintedOverTagSize * o.size_m * std::sqrt(2.0);
        if ((o.p_PG_P - t.p_PG_P).norm() < r + ro - 1e-12)
          return control::ConfigError{child(tb, "center_m"), "overlaps tag " + std::to_string(o.id)};
      }
    }
  }
  return std::nullopt;
}

TagLayout parse_tag_layout_yaml(const std::string& text, const std::string& file_name_for_errors) {
  const Parser ps(file_name_for_errors);
  const YAML::Node root = ps.load(text);
  if (!root.IsMap()) ps.fail("", "not a tag-layout file (expected a mapping)");
  ps.expect_map(root, "", {"object", "family", "planes"});
  TagLayout layout;
  layout.object = ps.text(ps.require(root, "", "object"), "object");
  if (root["family"]) layout.family = ps.text(root["family"], "family");
  const YAML::Node planes = ps.require(root, "", "planes");
  if (!planes.IsSequence() || planes.size() == 0) ps.fail("planes", "expected a list of planes", planes.Mark());
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const std::string base = element("planes", i);
    const YAML::Node n = planes[i];
    ps.expect_map(n, base,
                  {"name", "contact", "origin_m", "normal", "up", "half_extent_m", "albedo", "target", "support"});
    TagPlane p;
    p.name = ps.text(ps.require(n, base, "name"), child(base, "name"));
    if (n["contact"]) {
      const std::string c = ps.text(n["contact"], child(base, "contact"));
      if (c == "left") p.contact = 0;
      else if (c == "right") p.contact = 1;
      else if (c == "none") p.contact = -1;
      else ps.fail(child(base, "contact"), "must be left, right or none", n["contact"].Mark());
    }
    const Vector3d origin = ps.vector3(ps.require(n, base, "origin_m"), child(base, "origin_m"));
    const Vector3d normal = ps.vector3(ps.require(n, base, "normal"), child(base, "normal"));
    const Vector3d up = ps.vector3(ps.require(n, base, "up"), child(base, "up"));
    if (std::abs(normal.norm() - 1.0) > 1e-6) ps.fail(child(base, "normal"), "must be a unit vector");
    if (up.norm() < 1e-6 || up.normalized().cross(normal).norm() < 1e-3)
      ps.fail(child(base, "up"), "must not be zero or parallel to the normal");
    p.X_OP = plane_frame(origin, normal, up);
    p.half_extent_m = ps.vector2(ps.require(n, base, "half_extent_m"), child(base, "half_extent_m"));
    if (n["albedo"]) p.albedo = ps.number(n["albedo"], child(base, "albedo"));
    p.target = tag(ps, ps.require(n, base, "target"), child(base, "target"));
    if (n["support"]) {
      const YAML::Node s = n["support"];
      if (!s.IsSequence()) ps.fail(child(base, "support"), "expected a list of tags", s.Mark());
      for (std::size_t k = 0; k < s.size(); ++k) p.support.push_back(tag(ps, s[k], element(child(base, "support"), k)));
    }
    layout.planes.push_back(p);
  }
  if (auto e = validate(layout)) ps.fail(e->field, e->message);
  return layout;
}

TagLayout load_tag_layout_file(const std::string& path) { return parse_tag_layout_yaml(yaml::read_file(path), path); }

std::string tag_layout_to_yaml(const TagLayout& layout) {
  std::string s;
  s.append("# dualarm tag layout (docs/vision.md). Frame O: the object's; per plane z_P = normal (outward),\n");
  s.append("# y_P = up projected onto the plane, x_P = y_P x z_P. Tag size = edge of the black square [m];\n");
  s.append("# center_m = tag centre on the plane (x_P, y_P) [m].\n");
  s.append("object: ").append(layout.object).append("\n");
  s.append("family: ").append(layout.family).append("\n");
  s.append("planes:\n");
  for (const TagPlane& p : layout.planes) {
    s.append("  - name: ").append(p.name).append("\n");
    s.append("    contact: ").append(p.contact == 0 ? "left" : p.contact == 1 ? "right" : "none").append("\n");
    s.append("    origin_m: ").append(format_vector(p.X_OP.p)).append("\n");
    s.append("    normal: ").append(format_vector(p.X_OP.R.col(2))).append("\n");
    s.append("    up: ").append(format_vector(p.X_OP.R.col(1))).append("\n");
    s.append("    half_extent_m: ").append(format_vector2(p.half_extent_m)).append("\n");
    s.append("    albedo: ").append(format_number(p.albedo)).append("\n");
    s.append("    target: ").append(tag_to_yaml(p.target)).append("\n");
    s.append("    support:\n");
    for (const TagSpec& t : p.support) s.append("      - ").append(tag_to_yaml(t)).append("\n");
  }
  return s;
}

}  // namespace dualarm::config
