#include <dualarm/config/robot_config.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace dualarm::config {

using control::Arm;
using control::kArms;
using control::kNumArms;
using control::kNumJoints;
using control::Matrix3d;
using control::RobotModelParams;
using control::Transform;
using control::Vector3d;

namespace {

// Degrees <-> radians, written exactly as control/src/robot_model.cpp writes them so that a file
// holding 170 gives the very same double as the built-in model.
double deg_to_rad(double d) { return d * std::numbers::pi / 180.0; }
double rad_to_deg(double r) { return r * 180.0 / std::numbers::pi; }

constexpr double kQuaternionTolerance = 1e-6;  // | |q| - 1 | allowed before normalising
constexpr double kRpyWriteTolerance = 1e-14;   // max |R(rpy) - R| accepted by robot_to_yaml

// ---------------------------------------------------------------------------------------------
// Numbers as text: locale-independent, strict.

std::string format_shortest(double v) {
  if (v == 0.0) v = 0.0;  // never write "-0"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

std::string format_fixed(double v, int decimals) {
  char buf[512];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string s(buf, r.ptr);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

// Parses a YAML plain scalar as a double: decimal/exponent notation (optional leading '+') and
// YAML's .inf/-.inf/.nan spellings. Returns false if any character is left over.
bool parse_double(std::string_view s, double& out) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  static constexpr std::pair<std::string_view, double> kSpecial[] = {
      {".inf", inf},   {".Inf", inf},   {".INF", inf},   {"+.inf", inf}, {"+.Inf", inf},
      {"+.INF", inf},  {"-.inf", -inf}, {"-.Inf", -inf}, {"-.INF", -inf}, {".nan", nan},
      {".NaN", nan},   {".NAN", nan}};
  for (const auto& [text, value] : kSpecial) {
    if (s == text) {
      out = value;
      return true;
    }
  }
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

// The shortest decimal that parses back to exactly `target` (or as near as any double can) after
// `to_target` (deg_to_rad for angles), preferring plain notation ("170", not "1.7e+02"). Neighbours of
// the first guess are tried because x * 180 / pi followed by * pi / 180 need not return x itself.
template <class F>
std::string format_exact(double target, double first_guess, F to_target) {
  if (target == 0.0) return "0";
  std::array<double, 9> candidates{};
  candidates[0] = first_guess;
  double up = first_guess, down = first_guess;
  for (std::size_t k = 1; k < candidates.size(); k += 2) {
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
    candidates[k] = up;
    candidates[k + 1] = down;
  }
  // Not every double in radians is the image of a double in degrees; then the nearest image
  // (1 ulp off) is the best there is.
  std::string best;
  double best_error = std::numeric_limits<double>::infinity();
  const auto consider = [&](const std::string& s) {
    double back = 0.0;
    if (!parse_double(s, back)) return;
    const double error = std::abs(to_target(back) - target);
    if (error < best_error || (error == best_error && s.size() < best.size())) {
      best = s;
      best_error = error;
    }
  };
  for (double c : candidates) {
    for (int decimals = 0; decimals <= 17; ++decimals) consider(format_fixed(c, decimals));
    consider(format_shortest(c));
  }
  return best.empty() ? format_shortest(first_guess) : best;  // empty only for non-finite input
}

std::string format_metres(double v) { return format_shortest(v); }
std::string format_rad_as_deg(double r) {
  return format_exact(r, rad_to_deg(r), [](double d) { return deg_to_rad(d); });
}

// ---------------------------------------------------------------------------------------------
// Rotations.

Matrix3d rotation_from_rpy_rad(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Vector3d::UnitX()))
      .toRotationMatrix();
}

Matrix3d rotation_from_rpy_deg(const std::array<double, 3>& rpy) {
  return rotation_from_rpy_rad(deg_to_rad(rpy[0]), deg_to_rad(rpy[1]), deg_to_rad(rpy[2]));
}

// Inverse of rotation_from_rpy_rad: roll, pitch, yaw [rad]; yaw = 0 at gimbal lock.
std::array<double, 3> rpy_rad_from_rotation(const Matrix3d& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  if (std::hypot(R(0, 0), R(1, 0)) > 1e-9) {
    return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
  }
  // R = Ry(+-90) Rx(roll): row 1 is [0, cos(roll), -sin(roll)].
  return {std::atan2(-R(1, 2), R(1, 1)), pitch, 0.0};
}

std::string format_list(std::initializer_list<std::string> items) {
  std::string s = "[";
  bool first = true;
  for (const auto& item : items) {
    if (!first) s += ", ";
    s += item;
    first = false;
  }
  return s + "]";
}

// "rpy_deg: [..]" with the fewest decimals that reproduce R within kRpyWriteTolerance, or
// "quaternion_wxyz: [..]" when no rpy triple does (near gimbal lock).
std::string format_rotation(const Matrix3d& R) {
  const auto rpy = rpy_rad_from_rotation(R);
  const std::array<double, 3> deg{rad_to_deg(rpy[0]), rad_to_deg(rpy[1]), rad_to_deg(rpy[2])};
  for (int decimals = 0; decimals <= 16; ++decimals) {
    std::array<std::string, 3> text;
    std::array<double, 3> back{};
    bool ok = true;
    for (std::size_t k = 0; k < 3; ++k) {
      text[k] = format_fixed(deg[k], decimals);
      ok = ok && parse_double(text[k], back[k]);
    }
    if (ok && (rotation_from_rpy_deg(back) - R).cwiseAbs().maxCoeff() <= kRpyWriteTolerance)
      return "rpy_deg: " + format_list({text[0], text[1], text[2]});
  }
  const Eigen::Quaterniond q = Eigen::Quaterniond(R).normalized();
  return "quaternion_wxyz: " + format_list({format_shortest(q.w()), format_shortest(q.x()),
                                            format_shortest(q.y()), format_shortest(q.z())});
}

std::string format_pose(const Transform& X) {
  return "{position: " +
         format_list({format_metres(X.p.x()), format_metres(X.p.y()), format_metres(X.p.z())}) +
         ", " + format_rotation(X.R) + "}";
}

std::string format_vector(const Vector3d& v) {
  return format_list({format_metres(v.x()), format_metres(v.y()), format_metres(v.z())});
}

// ---------------------------------------------------------------------------------------------
// Parsing.

std::string child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}
std::string element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string at_line(const YAML::Mark& mark) {
  return mark.is_null() ? std::string() : " (line " + std::to_string(mark.line + 1) + ")";
}

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (empty value)";
    case YAML::NodeType::Scalar:
      return (node.Tag() == "!" ? "the quoted string \"" : "'") + node.Scalar() +
             (node.Tag() == "!" ? "\"" : "'");
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

using Keys = std::initializer_list<std::string_view>;

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& reason,
                         const YAML::Mark& mark = YAML::Mark::null_mark()) const {
    throw ConfigLoadError(file_, field, reason + at_line(mark));
  }

  YAML::Node load(const std::string& text) const {
    try {
      return YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw ConfigLoadError(file_, "",
                            "YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                                ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
    }
  }

  // `node` must be a mapping whose keys are all in `allowed`, each once.
  void expect_map(const YAML::Node& node, const std::string& path, Keys allowed) const {
    std::string expected;
    for (auto k : allowed) expected += (expected.empty() ? "" : ", ") + std::string(k);
    if (!node.IsMap()) {
      if (path.empty())
        throw ConfigLoadError(file_, "", "the top level must be a mapping with keys " + expected);
      fail(path, "expected a mapping with keys " + expected + ", got " + describe(node), node.Mark());
    }
    std::vector<std::string> seen;
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) fail(path, "keys must be plain names", kv.first.Mark());
      const std::string key = kv.first.Scalar();
      const std::string field = child(path, key);
      if (std::find(seen.begin(), seen.end(), key) != seen.end())
        fail(field, "duplicate key", kv.first.Mark());
      seen.push_back(key);
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::string hint;
      std::size_t best = 4;  // suggest only close matches
      for (auto k : allowed) {
        if (const std::size_t d = edit_distance(key, k); d < best) {
          best = d;
          hint = "; did you mean '" + std::string(k) + "'?";
        }
      }
      fail(field, "unknown key (expected one of: " + expected + ")" + hint, kv.first.Mark());
    }
  }

  YAML::Node require(const YAML::Node& map, const std::string& path, std::string_view key) const {
    const YAML::Node value = map[std::string(key)];
    if (!value.IsDefined()) {
      const YAML::Mark mark = map.Mark();
      throw ConfigLoadError(file_, child(path, key),
                            mark.is_null() ? std::string("missing field")
                                           : "missing field (in the mapping that starts at line " +
                                                 std::to_string(mark.line + 1) + ")");
    }
    return value;
  }

  double number(const YAML::Node& node, const std::string& field) {
    marks_[field] = node.Mark();
    if (!node.IsScalar()) fail(field, "expected a number, got " + describe(node), node.Mark());
    double value = 0.0;
    if (node.Tag() == "!" || !parse_double(node.Scalar(), value))
      fail(field, "expected a number, got " + describe(node), node.Mark());
    if (!std::isfinite(value))
      fail(field, "must be a finite number, got " + node.Scalar(), node.Mark());
    return value;
  }

  template <std::size_t N>
  std::array<double, N> numbers(const YAML::Node& node, const std::string& field) {
    marks_[field] = node.Mark();
    if (!node.IsSequence())
      fail(field, "expected a sequence of " + std::to_string(N) + " numbers, got " + describe(node),
           node.Mark());
    if (node.size() != N)
      fail(field, "expected " + std::to_string(N) + " numbers, got " + std::to_string(node.size()),
           node.Mark());
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number(node[i], element(field, i));
    marks_[field] = node.Mark();
    return out;
  }

  Vector3d vector3(const YAML::Node& node, const std::string& field) {
    const auto v = numbers<3>(node, field);
    return {v[0], v[1], v[2]};
  }

  std::string text(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail(field, "expected a string, got " + describe(node), node.Mark());
    return node.Scalar();
  }

  // {position: [x, y, z], rpy_deg: [r, p, y] | quaternion_wxyz: [w, x, y, z]}
  Transform pose(const YAML::Node& node, const std::string& path) {
    expect_map(node, path, {"position", "rpy_deg", "quaternion_wxyz"});
    Transform X;
    X.p = vector3(require(node, path, "position"), child(path, "position"));
    const YAML::Node rpy = node["rpy_deg"];
    const YAML::Node quat = node["quaternion_wxyz"];
    if (rpy.IsDefined() && quat.IsDefined())
      fail(path, "give either rpy_deg or quaternion_wxyz, not both", node.Mark());
    if (rpy.IsDefined()) {
      X.R = rotation_from_rpy_deg(numbers<3>(rpy, child(path, "rpy_deg")));
      rotation_key_[path] = "rpy_deg";
    } else if (quat.IsDefined()) {
      const std::string field = child(path, "quaternion_wxyz");
      const auto w = numbers<4>(quat, field);
      const Eigen::Quaterniond q(w[0], w[1], w[2], w[3]);
      if (!(std::abs(q.norm() - 1.0) <= kQuaternionTolerance))
        fail(field, "not a unit quaternion (|q| = " + format_shortest(q.norm()) + ", must be 1 within 1e-6)",
             quat.Mark());
      X.R = q.normalized().toRotationMatrix();
      rotation_key_[path] = "quaternion_wxyz";
    } else {
      fail(path, "missing rotation: give rpy_deg [deg] or quaternion_wxyz", node.Mark());
    }
    return X;
  }

  // A control::validate() field name as the YAML path the user edits.
  std::string yaml_field(const std::string& control_field) const {
    static constexpr std::pair<std::string_view, std::string_view> kJointSuffixes[] = {
        {".limits", ".limits_deg"}, {".velocity_limit", ".velocity_limit_deg_s"}};
    const std::string& f = control_field;
    if (f.rfind("joints[", 0) == 0) {
      for (const auto& [from, to] : kJointSuffixes)
        if (f.size() > from.size() && f.compare(f.size() - from.size(), from.size(), from) == 0)
          return f.substr(0, f.size() - from.size()) + std::string(to);
      return f;  // .axis, .point
    }
    if (f.rfind("home[", 0) == 0) return "home_deg" + f.substr(4);
    static constexpr std::string_view kRotation = ".rotation";
    if (f.size() > kRotation.size() &&
        f.compare(f.size() - kRotation.size(), kRotation.size(), kRotation) == 0) {
      const std::string frame = f.substr(0, f.size() - kRotation.size());
      const auto it = rotation_key_.find(frame);
      return it == rotation_key_.end() ? f : child(frame, it->second);
    }
    return f;  // flange|tool|camera.left|right.position
  }

  YAML::Mark mark_of(const std::string& field) const {
    const auto it = marks_.find(field);
    return it == marks_.end() ? YAML::Mark::null_mark() : it->second;
  }

 private:
  std::string file_;
  std::map<std::string, YAML::Mark> marks_;          // YAML path -> where it is in the file
  std::map<std::string, std::string> rotation_key_;  // "flange.left" -> "rpy_deg"
};

std::array<Transform, kNumArms> pose_pair(Parser& p, const YAML::Node& node, const std::string& path) {
  p.expect_map(node, path, {"left", "right"});
  std::array<Transform, kNumArms> out{};
  for (Arm arm : kArms) {
    const char* side = control::arm_name(arm);
    out[static_cast<std::size_t>(control::arm_index(arm))] =
        p.pose(p.require(node, path, side), child(path, side));
  }
  return out;
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    throw ConfigLoadError(path, "", "cannot open file (no such file)");
  if (std::filesystem::is_directory(status))
    throw ConfigLoadError(path, "", "cannot open file (it is a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigLoadError(path, "", "cannot open file (permission denied or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigLoadError(path, "", "cannot read file");
  return text.str();
}

std::string join_what(const std::string& file, const std::string& field, const std::string& reason) {
  return field.empty() ? file + ": " + reason : file + ": " + field + ": " + reason;
}

}  // namespace

ConfigLoadError::ConfigLoadError(std::string file, std::string field, std::string reason)
    : std::runtime_error(join_what(file, field, reason)),
      file_(std::move(file)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

RobotModelParams parse_robot_yaml(const std::string& text, const std::string& file_name_for_errors) {
  Parser p(file_name_for_errors);
  const YAML::Node root = p.load(text);
  p.expect_map(root, "", {"name", "joints", "home_deg", "flange", "tool", "camera", "camera_intrinsics"});

  RobotModelParams params;
  params.name = p.text(p.require(root, "", "name"), "name");

  const YAML::Node joints = p.require(root, "", "joints");
  if (!joints.IsSequence())
    p.fail("joints", "expected a sequence of 15 joints, got " + describe(joints), joints.Mark());
  if (joints.size() != static_cast<std::size_t>(kNumJoints))
    p.fail("joints",
           "expected 15 joints (torso, left s l e u r b t, right s l e u r b t), got " +
               std::to_string(joints.size()),
           joints.Mark());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const YAML::Node j = joints[i];
    const std::string path = element("joints", i);
    p.expect_map(j, path, {"name", "axis", "point", "limits_deg", "velocity_limit_deg_s"});
    auto& out = params.joints[i];
    out.name = p.text(p.require(j, path, "name"), child(path, "name"));
    out.h_B = p.vector3(p.require(j, path, "axis"), child(path, "axis"));
    out.p_B = p.vector3(p.require(j, path, "point"), child(path, "point"));
    const auto limits = p.numbers<2>(p.require(j, path, "limits_deg"), child(path, "limits_deg"));
    out.lower_rad = deg_to_rad(limits[0]);
    out.upper_rad = deg_to_rad(limits[1]);
    out.velocity_max_rad_s = deg_to_rad(
        p.number(p.require(j, path, "velocity_limit_deg_s"), child(path, "velocity_limit_deg_s")));
  }

  const auto home = p.numbers<kNumJoints>(p.require(root, "", "home_deg"), "home_deg");
  for (int i = 0; i < kNumJoints; ++i) params.q_home[i] = deg_to_rad(home[static_cast<std::size_t>(i)]);

  params.X_BF0 = pose_pair(p, p.require(root, "", "flange"), "flange");
  params.X_FT = pose_pair(p, p.require(root, "", "tool"), "tool");
  params.X_FC = pose_pair(p, p.require(root, "", "camera"), "camera");
  // Optional: without it both wrist cameras are control::default_wrist_camera().
  if (const YAML::Node K = root["camera_intrinsics"]; K.IsDefined()) {
    p.expect_map(K, "camera_intrinsics", {"left", "right"});
    for (Arm arm : kArms) {
      const std::string path = child("camera_intrinsics", control::arm_name(arm));
      const YAML::Node side = p.require(K, "camera_intrinsics", control::arm_name(arm));
      p.expect_map(side, path, {"image_px", "focal_px", "principal_px", "distortion"});
      control::CameraIntrinsics& out = params.camera_intrinsics[static_cast<std::size_t>(control::arm_index(arm))];
      const std::string image_field = child(path, "image_px");
      const YAML::Node image_node = p.require(side, path, "image_px");
      const auto image = p.numbers<2>(image_node, image_field);
      for (double v : image)
        if (v != std::floor(v) || v < 16.0 || v > 8192.0)
          p.fail(image_field, "width and height must be whole numbers of pixels, 16..8192", image_node.Mark());
      out.width_px = static_cast<int>(image[0]);
      out.height_px = static_cast<int>(image[1]);
      const auto focal = p.numbers<2>(p.require(side, path, "focal_px"), child(path, "focal_px"));
      out.fx_px = focal[0];
      out.fy_px = focal[1];
      const auto principal = p.numbers<2>(p.require(side, path, "principal_px"), child(path, "principal_px"));
      out.cx_px = principal[0];
      out.cy_px = principal[1];
      out.distortion = p.numbers<5>(p.require(side, path, "distortion"), child(path, "distortion"));
    }
  }

  if (const auto error = control::validate(params)) {
    const std::string field = p.yaml_field(error->field);
    std::string reason = error->message;
    // Say the numbers in the file's units where control's message has none.
    if (field.rfind("home_deg[", 0) == 0) {
      const auto i = static_cast<std::size_t>(std::stoi(field.substr(9)));
      reason += " (home_deg[" + std::to_string(i) + "] = " + format_shortest(home[i]) +
                ", limits_deg of joints[" + std::to_string(i) + "] = " +
                format_list({format_rad_as_deg(params.joints[i].lower_rad),
                             format_rad_as_deg(params.joints[i].upper_rad)}) +
                ")";
    }
    p.fail(field, reason, p.mark_of(field));
  }
  return params;
}

RobotModelParams load_robot_file(const std::string& path) {
  return parse_robot_yaml(read_file(path), path);
}

std::string robot_to_yaml(const RobotModelParams& params) {
  std::ostringstream out;
  YAML::Emitter name;
  name << params.name;
  out << "# dualarm robot model (format: docs/robot-model.md). Lengths [m], angles [deg].\n";
  out << "name: " << name.c_str() << "\n";
  out << "joints:  # order: torso, left s l e u r b t, right s l e u r b t; axis and point at q = 0 in B\n";
  for (const auto& j : params.joints) {
    YAML::Emitter joint_name;
    joint_name << j.name;
    out << "  - name: " << joint_name.c_str() << "\n";
    out << "    axis: " << format_vector(j.h_B) << "\n";
    out << "    point: " << format_vector(j.p_B) << "\n";
    out << "    limits_deg: " << format_list({format_rad_as_deg(j.lower_rad), format_rad_as_deg(j.upper_rad)})
        << "\n";
    out << "    velocity_limit_deg_s: " << format_rad_as_deg(j.velocity_max_rad_s) << "\n";
  }
  out << "home_deg: [";
  for (int i = 0; i < kNumJoints; ++i) out << (i ? ", " : "") << format_rad_as_deg(params.q_home[i]);
  out << "]\n";
  const std::pair<const char*, const std::array<Transform, kNumArms>*> frames[] = {
      {"flange:  # flange pose at q = 0 in B", &params.X_BF0},
      {"tool:  # contact pad in the flange frame", &params.X_FT},
      {"camera:  # camera optical frame (z forward, x right, y down) in the flange frame", &params.X_FC}};
  for (const auto& [header, poses] : frames) {
    out << header << "\n";
    for (Arm arm : kArms)
      out << "  " << control::arm_name(arm) << ": "
          << format_pose((*poses)[static_cast<std::size_t>(control::arm_index(arm))]) << "\n";
  }
  out << "camera_intrinsics:  # pinhole [px], pixel centres at integers; distortion k1 k2 p1 p2 k3 (OpenCV)\n";
  for (Arm arm : kArms) {
    const control::CameraIntrinsics& K = params.camera_intrinsics[static_cast<std::size_t>(control::arm_index(arm))];
    out << "  " << control::arm_name(arm) << ": {image_px: "
        << format_list({format_shortest(K.width_px), format_shortest(K.height_px)})
        << ", focal_px: " << format_list({format_shortest(K.fx_px), format_shortest(K.fy_px)})
        << ", principal_px: " << format_list({format_shortest(K.cx_px), format_shortest(K.cy_px)})
        << ", distortion: "
        << format_list({format_shortest(K.distortion[0]), format_shortest(K.distortion[1]),
                        format_shortest(K.distortion[2]), format_shortest(K.distortion[3]),
                        format_shortest(K.distortion[4])})
        << "}\n";
  }
  return out.str();
}

TargetPair parse_target_yaml(const std::string& text, const std::string& file_name_for_errors) {
  Parser p(file_name_for_errors);
  const YAML::Node root = p.load(text);
  return TargetPair{pose_pair(p, root, "")};
}

TargetPair load_target_file(const std::string& path) {
  return parse_target_yaml(read_file(path), path);
}

}  // namespace dualarm::config
