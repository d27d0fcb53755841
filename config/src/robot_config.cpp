#include <dualarm/config/robot_config.hpp>
#include <dualarm/config/yaml_fields.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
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

// The shared YAML field reader (yaml_fields.hpp).
using yaml::child;
using yaml::describe;
using yaml::element;
using yaml::format_number;
using yaml::format_vector;
using yaml::parse_double;
using yaml::Parser;
using yaml::read_file;

// Degrees <-> radians, written exactly as control/src/robot_model.cpp writes them so that a file
// holding 170 gives the very same double as the built-in model.
double deg_to_rad(double d) { return d * std::numbers::pi / 180.0; }
double rad_to_deg(double r) { return r * 180.0 / std::numbers::pi; }

constexpr double kQuaternionTolerance = 1e-6;  // | |q| - 1 | allowed before normalising
constexpr double kRpyWriteTolerance = 1e-14;   // max |R(rpy) - R| accepted by robot_to_yaml

// ---------------------------------------------------------------------------------------------
// Numbers as text: locale-independent, strict.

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
    consider(format_number(c));
  }
  return best.empty() ? format_number(first_guess) : best;  // empty only for non-finite input
}

std::string format_metres(double v) { return format_number(v); }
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
  return "quaternion_wxyz: " +
         format_list({format_number(q.w()), format_number(q.x()), format_number(q.y()), format_number(q.z())});
}

std::string format_pose(const Transform& X) {
  return "{position: " + format_list({format_metres(X.p.x()), format_metres(X.p.y()), format_metres(X.p.z())}) + ", " +
         format_rotation(X.R) + "}";
}

// ---------------------------------------------------------------------------------------------
// Parsing.

// Which rotation key each pose used ("flange.left" -> "rpy_deg"), to name control::validate()'s
// ".rotation" fields as the key the file has.
using RotationKeys = std::map<std::string, std::string>;

// {position: [x, y, z], rpy_deg: [r, p, y] | quaternion_wxyz: [w, x, y, z]}
Transform pose(const Parser& p, const YAML::Node& node, const std::string& path, RotationKeys& rotation_key) {
  p.expect_map(node, path, {"position", "rpy_deg", "quaternion_wxyz"});
  Transform X;
  X.p = p.vector3(p.require(node, path, "position"), child(path, "position"));
  const YAML::Node rpy = node["rpy_deg"];
  const YAML::Node quat = node["quaternion_wxyz"];
  if (rpy.IsDefined() && quat.IsDefined())
    p.fail(path, "give either rpy_deg or quaternion_wxyz, not both", node.Mark());
  if (rpy.IsDefined()) {
    X.R = rotation_from_rpy_deg(p.numbers<3>(rpy, child(path, "rpy_deg")));
    rotation_key[path] = "rpy_deg";
  } else if (quat.IsDefined()) {
    const std::string field = child(path, "quaternion_wxyz");
    const auto w = p.numbers<4>(quat, field);
    const Eigen::Quaterniond q(w[0], w[1], w[2], w[3]);
    if (!(std::abs(q.norm() - 1.0) <= kQuaternionTolerance))
      p.fail(field, "not a unit quaternion (|q| = " + format_number(q.norm()) + ", must be 1 within 1e-6)",
             quat.Mark());
    X.R = q.normalized().toRotationMatrix();
    rotation_key[path] = "quaternion_wxyz";
  } else {
    p.fail(path, "missing rotation: give rpy_deg [deg] or quaternion_wxyz", node.Mark());
  }
  return X;
}

// A control::validate() field name as the YAML path the user edits.
std::string yaml_field(const std::string& control_field, const RotationKeys& rotation_key) {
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
  if (f.size() > kRotation.size() && f.compare(f.size() - kRotation.size(), kRotation.size(), kRotation) == 0) {
    const std::string frame = f.substr(0, f.size() - kRotation.size());
    const auto it = rotation_key.find(frame);
    return it == rotation_key.end() ? f : child(frame, it->second);
  }
  return f;  // flange|tool|camera.left|right.position
}

std::array<Transform, kNumArms> pose_pair(const Parser& p, const YAML::Node& node, const std::string& path,
                                          RotationKeys& rotation_key) {
  p.expect_map(node, path, {"left", "right"});
  std::array<Transform, kNumArms> out{};
  for (Arm arm : kArms) {
    const char* side = control::arm_name(arm);
    out[static_cast<std::size_t>(control::arm_index(arm))] = pose(p, p.require(node, path, side), child(path, side),
                                                                  rotation_key);
  }
  return out;
}

}  // namespace

RobotModelParams parse_robot_yaml(const std::string& text, const std::string& file_name_for_errors) {
  const Parser p(file_name_for_errors);
  RotationKeys rotation_key;
  const YAML::Node root = p.load(text);
  p.expect_map(root, "", {"name", "joints", "home_deg", "flange", "tool", "camera", "camera_intrinsics"});

  RobotModelParams params;
  params.name = p.text(p.require(root, "", "name"), "name");

  const YAML::Node joints = p.require(root, "", "joints");
  if (!joints.IsSequence())
    p.fail("joints", "expected a sequence of 15 joints, got " + describe(joints), joints.Mark());
  if (joints.size() != static_cast<std::size_t>(kNumJoints))
    p.fail("joints",
           "expected 15 joints (torso, left s l e u r b t, right s l e u r b t), got " + std::to_string(joints.size()),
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

  params.X_BF0 = pose_pair(p, p.require(root, "", "flange"), "flange", rotation_key);
  params.X_FT = pose_pair(p, p.require(root, "", "tool"), "tool", rotation_key);
  params.X_FC = pose_pair(p, p.require(root, "", "camera"), "camera", rotation_key);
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
    const std::string field = yaml_field(error->field, rotation_key);
    std::string reason = error->message;
    // Say the numbers in the file's units where control's message has none.
    if (field.rfind("home_deg[", 0) == 0) {
      const auto i = static_cast<std::size_t>(std::stoi(field.substr(9)));
      reason += " (home_deg[" + std::to_string(i) + "] = " + format_number(home[i]) + ", limits_deg of joints[" +
                std::to_string(i) + "] = " +
                format_list(
                    {format_rad_as_deg(params.joints[i].lower_rad), format_rad_as_deg(params.joints[i].upper_rad)}) +
                ")";
    }
    p.fail(field, reason, p.mark_of(field));
  }
  return params;
}

RobotModelParams load_robot_file(const std::string& path) { return parse_robot_yaml(read_file(path), path); }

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
    out << "    limits_deg: " << format_list({format_rad_as_deg(j.lower_rad), format_rad_as_deg(j.upper_rad)}) << "\n";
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
    out << "  " << control::arm_name(arm)
        << ": {image_px: " << format_list({format_number(K.width_px), format_number(K.height_px)})
        << ", focal_px: " << format_list({format_number(K.fx_px), format_number(K.fy_px)})
        << ", principal_px: " << format_list({format_number(K.cx_px), format_number(K.cy_px)}) << ", distortion: "
        << format_list({format_number(K.distortion[0]), format_number(K.distortion[1]), format_number(K.distortion[2]),
                        format_number(K.distortion[3]), format_number(K.distortion[4])})
        << "}\n";
  }
  return out.str();
}

TargetPair parse_target_yaml(const std::string& text, const std::string& file_name_for_errors) {
  const Parser p(file_name_for_errors);
  RotationKeys rotation_key;
  const YAML::Node root = p.load(text);
  return TargetPair{pose_pair(p, root, "", rotation_key)};
}

TargetPair load_target_file(const std::string& path) { return parse_target_yaml(read_file(path), path); }

}  // namespace dualarm::config
