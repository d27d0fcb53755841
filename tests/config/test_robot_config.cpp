// Robot-model and target files: the shipped SDA10 file is the built-in model, robot_to_yaml round
// trips exactly, and every kind of bad field is rejected naming the file and the exact YAML path
// (one parameterized case per rule; each fails if that check is missing).
#include <dualarm/config/robot_config.hpp>
#include <dualarm/control/kinematics.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

namespace dualarm::config {
namespace {

using control::Arm;
using control::kArms;
using control::kNumJoints;
using control::Matrix3d;
using control::RobotModelParams;
using control::Transform;
using control::Vector3d;

std::string source_path(const std::string& relative) { return std::string(DUALARM_SOURCE_DIR) + "/" + relative; }

double deg(double d) { return d * std::numbers::pi / 180.0; }

Matrix3d rpy(double roll_deg, double pitch_deg, double yaw_deg) {
  return (Eigen::AngleAxisd(deg(yaw_deg), Vector3d::UnitZ()) * Eigen::AngleAxisd(deg(pitch_deg), Vector3d::UnitY()) *
          Eigen::AngleAxisd(deg(roll_deg), Vector3d::UnitX()))
      .toRotationMatrix();
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// Every number of a and b within tol_scalar (points, limits, velocities, home, positions) and
// tol_rotation (rotation matrix entries); names equal.
void expect_params_near(const RobotModelParams& a, const RobotModelParams& b, double tol_scalar, double tol_rotation) {
  EXPECT_EQ(a.name, b.name);
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    SCOPED_TRACE("joint " + std::to_string(i));
    const auto &ja = a.joints[i], &jb = b.joints[i];
    EXPECT_EQ(ja.name, jb.name);
    EXPECT_LE(max_abs(ja.h_B - jb.h_B), tol_scalar);
    EXPECT_LE(max_abs(ja.p_B - jb.p_B), tol_scalar);
    EXPECT_LE(std::abs(ja.lower_rad - jb.lower_rad), tol_scalar);
    EXPECT_LE(std::abs(ja.upper_rad - jb.upper_rad), tol_scalar);
    EXPECT_LE(std::abs(ja.velocity_max_rad_s - jb.velocity_max_rad_s), tol_scalar);
  }
  EXPECT_LE(max_abs(a.q_home - b.q_home), tol_scalar);
  for (std::size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE("arm " + std::to_string(k));
    EXPECT_LE(max_abs(a.X_BF0[k].p - b.X_BF0[k].p), tol_scalar);
    EXPECT_LE(max_abs(a.X_FT[k].p - b.X_FT[k].p), tol_scalar);
    EXPECT_LE(max_abs(a.X_FC[k].p - b.X_FC[k].p), tol_scalar);
    EXPECT_LE(max_abs(a.X_BF0[k].R - b.X_BF0[k].R), tol_rotation);
    EXPECT_LE(max_abs(a.X_FT[k].R - b.X_FT[k].R), tol_rotation);
    EXPECT_LE(max_abs(a.X_FC[k].R - b.X_FC[k].R), tol_rotation);
    const control::CameraIntrinsics &Ka = a.camera_intrinsics[k], &Kb = b.camera_intrinsics[k];
    EXPECT_EQ(Ka.width_px, Kb.width_px);
    EXPECT_EQ(Ka.height_px, Kb.height_px);
    EXPECT_LE(std::abs(Ka.fx_px - Kb.fx_px), tol_scalar);
    EXPECT_LE(std::abs(Ka.fy_px - Kb.fy_px), tol_scalar);
    EXPECT_LE(std::abs(Ka.cx_px - Kb.cx_px), tol_scalar);
    EXPECT_LE(std::abs(Ka.cy_px - Kb.cy_px), tol_scalar);
    for (std::size_t i = 0; i < 5; ++i) EXPECT_LE(std::abs(Ka.distortion[i] - Kb.distortion[i]), tol_scalar);
  }
}

// ---------------------------------------------------------------------------------------------
// Good files.

TEST(RobotFile, ShippedSda10EqualsBuiltInModel) {
  const RobotModelParams loaded = load_robot_file(source_path("config/robots/sda10.yaml"));
  expect_params_near(loaded, control::sda10_params(), 1e-12, 1e-12);
  EXPECT_FALSE(control::validate(loaded).has_value());
}

TEST(RobotYaml, BuiltInRoundTripsExactly) {
  const RobotModelParams p = control::sda10_params();
  const RobotModelParams back = parse_robot_yaml(robot_to_yaml(p), "sda10.yaml");
  expect_params_near(back, p, 0.0, 1e-14);  // every scalar bit-identical
}

TEST(RobotYaml, BuiltInIsWrittenWithPlainNumbers) {
  const std::string text = robot_to_yaml(control::sda10_params());
  EXPECT_NE(text.find("limits_deg: [-170, 170]"), std::string::npos) << text;
  EXPECT_NE(text.find("velocity_limit_deg_s: 130"), std::string::npos) << text;
  EXPECT_NE(
      text.find(
          "home_deg: [0, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8]"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("rpy_deg: [-90, 0, 0]"), std::string::npos) << text;
  EXPECT_EQ(text.find("e+"), std::string::npos) << text;
  EXPECT_EQ(text.find("-0,"), std::string::npos) << text;
}

Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

// Random valid models (random axes, points, limits, names that need quoting, rotations including
// gimbal lock) survive robot_to_yaml -> parse_robot_yaml: lengths exactly, angles to 1 ulp (not
// every radian double is d * pi / 180 of a degree double), rotations to 1e-14.
TEST(RobotYaml, RandomModelsRoundTrip) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<std::string> names = {"plain", "with: colon", "# hash", "'quote\"", "", "0.5", "trailing space "};
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    RobotModelParams p = control::sda10_params();
    p.name = names[static_cast<std::size_t>(trial) % names.size()];
    for (std::size_t i = 0; i < p.joints.size(); ++i) {
      auto& j = p.joints[i];
      j.name = names[(i + static_cast<std::size_t>(trial)) % names.size()];
      j.h_B = Vector3d(u(rng), u(rng), u(rng)).normalized();
      j.p_B = Vector3d(u(rng), u(rng), 2.0 * u(rng));
      j.lower_rad = -3.0 * std::abs(u(rng)) - 1e-3;
      j.upper_rad = 3.0 * std::abs(u(rng)) + 1e-3;
      j.velocity_max_rad_s = 0.01 + 5.0 * std::abs(u(rng));
      p.q_home[static_cast<Eigen::Index>(i)] = j.lower_rad + (j.upper_rad - j.lower_rad) * 0.5 * (1.0 + u(rng));
    }
    for (std::size_t k = 0; k < 2; ++k) {
      p.X_BF0[k] = Transform{random_rotation(rng), Vector3d(u(rng), u(rng), u(rng))};
      p.X_FT[k] = Transform{random_rotation(rng), Vector3d(u(rng), u(rng), u(rng)) * 1e-3};
      p.X_FC[k] = Transform{random_rotation(rng), Vector3d(u(rng), u(rng), u(rng))};
    }
    // Gimbal lock (pitch +-90 deg) and a rotation just next to it.
    p.X_FT[0].R = rpy(37.0 + trial, 90.0, 0.0);
    p.X_FT[1].R = rpy(-12.0, -90.0, 20.0 + trial);
    p.X_FC[0].R = rpy(10.0, 90.0 - 1e-7, 30.0);
    ASSERT_FALSE(control::validate(p).has_value());
    const std::string text = robot_to_yaml(p);
    const RobotModelParams back = parse_robot_yaml(text, "random.yaml");
    expect_params_near(back, p, 1e-15, 1e-14);
    for (std::size_t i = 0; i < p.joints.size(); ++i) {
      EXPECT_EQ(back.joints[i].h_B, p.joints[i].h_B);
      EXPECT_EQ(back.joints[i].p_B, p.joints[i].p_B);
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << text;
      break;
    }
  }
}

// rpy_deg is URDF's R = Rz(yaw) Ry(pitch) Rx(roll); quaternion_wxyz is [w, x, y, z].
TEST(RobotYaml, RotationConventions) {
  std::string text = robot_to_yaml(control::sda10_params());
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  // flange.left, tool.left, camera.left come in this order.
  replace("rpy_deg: [-90, 0, 0]", "rpy_deg: [30, 20, 10]");
  const double c = std::cos(deg(25.0)), s = std::sin(deg(25.0));
  replace("rpy_deg: [0, 0, 0]", "quaternion_wxyz: [" + std::to_string(c) + ", 0, 0, " + std::to_string(s) + "]");
  // |q| = 1 + 5e-7 is inside the 1e-6 tolerance: accepted and normalised.
  replace("rpy_deg: [0, -10, 0]", "quaternion_wxyz: [1.0000005, 0, 0, 0]");
  const RobotModelParams p = parse_robot_yaml(text, "conventions.yaml");

  const Matrix3d expected = Eigen::AngleAxisd(deg(10.0), Vector3d::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(deg(20.0), Vector3d::UnitY()).toRotationMatrix() *
                            Eigen::AngleAxisd(deg(30.0), Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LE(max_abs(p.X_BF0[0].R - expected), 1e-15);
  EXPECT_LE(max_abs(p.X_FT[0].R - Eigen::AngleAxisd(deg(50.0), Vector3d::UnitZ()).toRotationMatrix()), 1e-6);
  EXPECT_LE(max_abs(p.X_FC[0].R - Matrix3d::Identity()), 1e-15);
  EXPECT_LE(max_abs(p.X_FC[0].R.transpose() * p.X_FC[0].R - Matrix3d::Identity()), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Bad robot files: each case edits the text robot_to_yaml(sda10_params()) writes, in one place.

struct Edit {
  std::string anchor;  ///< search for `from` after the first occurrence of this ("" = start)
  std::string from;    ///< text to replace ("" = the whole document)
  std::string to;
  std::string until;  ///< if set, replace from `from` up to (not including) this
};

struct BadCase {
  std::string name;
  Edit edit;
  std::string field;            ///< expected ConfigLoadError::field(), exactly
  std::string reason_contains;  ///< a word the reason must contain
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

// Applies `e`; fails the test (and returns "") if the text to edit is not there, so that a change
// of the writer's format cannot turn a case into a silent pass.
std::string apply(std::string text, const Edit& e) {
  if (e.from.empty()) return e.to;
  const auto start = e.anchor.empty() ? 0 : text.find(e.anchor);
  EXPECT_NE(start, std::string::npos) << "anchor not found: " << e.anchor;
  const auto at = text.find(e.from, start == std::string::npos ? 0 : start);
  EXPECT_NE(at, std::string::npos) << "text to edit not found: " << e.from;
  if (start == std::string::npos || at == std::string::npos) return {};
  std::size_t end = at + e.from.size();
  if (!e.until.empty()) {
    end = text.find(e.until, at);
    EXPECT_NE(end, std::string::npos) << "end of edit not found: " << e.until;
    if (end == std::string::npos) return {};
  }
  return text.replace(at, end - at, e.to);
}

// joints[4] is left_u: axis [0, 0, 1], point [0.1, 0.625, 1.2], limits [-135, 135], 170 deg/s.
const char* const kLeftU = "- name: left_u";

const std::vector<BadCase> kBadRobotCases = {
    // Malformed YAML and wrong top level.
    {"YamlSyntax", {"", "home_deg: [", "home_deg: [[", ""}, "", "line"},
    {"TopLevelIsASequence", {"", "", "- a\n- b\n", ""}, "", "mapping"},
    {"EmptyDocument", {"", "", "", ""}, "", "mapping"},
    // Missing fields.
    {"MissingTopLevelField", {"", "home_deg: [", "", "flange:"}, "home_deg", "missing"},
    {"MissingJointField",
     {kLeftU, "    velocity_limit_deg_s: 170\n", "", ""},
     "joints[4].velocity_limit_deg_s",
     "missing"},
    {"MissingSide", {"tool:", "  right: ", "", "camera:"}, "tool.right", "missing"},
    {"MissingPosition", {"camera:", "{position: [0.07, 0, 0], ", "{", ""}, "camera.left.position", "missing"},
    {"MissingRotation", {"tool:", ", rpy_deg: [0, 0, 0]}", "}", ""}, "tool.left", "rotation"},
    // Wrong types.
    {"NameNotAString", {"", "name: motoman_sda10", "name: [a, b]", ""}, "name", "string"},
    {"StringInAxis", {kLeftU, "axis: [0, 0, 1]", "axis: [0, zero, 1]", ""}, "joints[4].axis[1]", "number"},
    {"QuotedNumber",
     {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: \"170\"", ""},
     "joints[4].velocity_limit_deg_s",
     "quoted"},
    {"MappingWhereNumber",
     {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: {a: 1}", ""},
     "joints[4].velocity_limit_deg_s",
     "number"},
    {"EmptyValue", {kLeftU, "point: [0.1, 0.625, 1.2]", "point:", ""}, "joints[4].point", "sequence"},
    {"SequenceWhereMapping",
     {"flange:", "{position: [0.1, 1.14, 1.2], rpy_deg: [-90, 0, 0]}", "[0.1, 1.14, 1.2]", ""},
     "flange.left",
     "mapping"},
    {"JointsNotASequence", {"", "joints:", "joints: 15\n", "home_deg:"}, "joints", "sequence"},
    // Wrong sizes.
    {"FourteenJoints", {"", "  - name: right_t\n", "", "home_deg:"}, "joints", "15"},
    {"TwoElementAxis", {kLeftU, "axis: [0, 0, 1]", "axis: [0, 0]", ""}, "joints[4].axis", "3"},
    {"FourteenHome", {"", "home_deg: [0, 24.3, 27.6, ", "home_deg: [0, 27.6, ", ""}, "home_deg", "15"},
    {"ThreeLimits", {kLeftU, "limits_deg: [-135, 135]", "limits_deg: [-135, 0, 135]", ""}, "joints[4].limits_deg", "2"},
    {"FourRpy", {"flange:", "rpy_deg: [-90, 0, 0]", "rpy_deg: [-90, 0, 0, 0]", ""}, "flange.left.rpy_deg", "3"},
    {"ThreeElementQuaternion",
     {"tool:", "rpy_deg: [0, 0, 0]", "quaternion_wxyz: [1, 0, 0]", ""},
     "tool.left.quaternion_wxyz",
     "4"},
    // Unknown and duplicate keys.
    {"UnknownJointKey",
     {kLeftU, "velocity_limit_deg_s:", "velocity_limt_deg_s:", ""},
     "joints[4].velocity_limt_deg_s",
     "did you mean 'velocity_limit_deg_s'"},
    {"UnknownTopLevelKey", {"", "name: motoman_sda10", "name: motoman_sda10\ncolour: blue", ""}, "colour", "unknown"},
    {"UnknownPoseKey", {"camera:", "rpy_deg:", "rpy:", ""}, "camera.left.rpy", "unknown"},
    {"UnknownSide", {"tool:", "  right:", "  rigth:", ""}, "tool.rigth", "unknown"},
    {"DuplicateKey", {kLeftU, "    point:", "    axis: [0, 0, 1]\n    point:", ""}, "joints[4].axis", "duplicate"},
    // Non-finite numbers.
    {"NanInPoint", {kLeftU, "point: [0.1, 0.625, 1.2]", "point: [0.1, .nan, 1.2]", ""}, "joints[4].point[1]", "finite"},
    {"InfVelocity",
     {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: .inf", ""},
     "joints[4].velocity_limit_deg_s",
     "finite"},
    {"InfLimit",
     {kLeftU, "limits_deg: [-135, 135]", "limits_deg: [-.inf, 135]", ""},
     "joints[4].limits_deg[0]",
     "finite"},
    {"InfHome", {"", "home_deg: [0, 24.3, 27.6, ", "home_deg: [0, 24.3, -.inf, ", ""}, "home_deg[2]", "finite"},
    {"NanRpy", {"tool:", "rpy_deg: [0, 0, 0]", "rpy_deg: [0, .nan, 0]", ""}, "tool.left.rpy_deg[1]", "finite"},
    {"InfPosition",
     {"  right: {position: [0.1, -1.14", "0.1, -1.14", "-.inf, -1.14", ""},
     "flange.right.position[0]",
     "finite"},
    // Semantic checks (control::validate), reported as YAML paths.
    {"NonUnitAxis", {kLeftU, "axis: [0, 0, 1]", "axis: [0, 0, 0.5]", ""}, "joints[4].axis", "unit"},
    {"ZeroAxis", {kLeftU, "axis: [0, 0, 1]", "axis: [0, 0, 0]", ""}, "joints[4].axis", "unit"},
    {"UnorderedLimits",
     {kLeftU, "limits_deg: [-135, 135]", "limits_deg: [135, -135]", ""},
     "joints[4].limits_deg",
     "below"},
    {"EqualLimits", {kLeftU, "limits_deg: [-135, 135]", "limits_deg: [-30, -30]", ""}, "joints[4].limits_deg", "below"},
    {"ZeroVelocityLimit",
     {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: 0", ""},
     "joints[4].velocity_limit_deg_s",
     "positive"},
    {"NegativeVelocityLimit",
     {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: -170", ""},
     "joints[4].velocity_limit_deg_s",
     "positive"},
    {"HomeOutsideLimits",
     {"", "home_deg: [0, 24.3, 27.6, ", "home_deg: [0, 24.3, 120, ", ""},
     "home_deg[2]",
     "limits_deg of joints[2] = [-110, 110]"},
    {"NonUnitQuaternion",
     {"tool:", "rpy_deg: [0, 0, 0]", "quaternion_wxyz: [1.00001, 0, 0, 0]", ""},
     "tool.left.quaternion_wxyz",
     "unit quaternion"},
    {"QuaternionJustOutsideTolerance",
     {"camera:", "rpy_deg: [0, -10, 0]", "quaternion_wxyz: [0.999998, 0, 0, 0]", ""},
     "camera.left.quaternion_wxyz",
     "unit quaternion"},
    {"BothRotations",
     {"tool:", "rpy_deg: [0, 0, 0]", "rpy_deg: [0, 0, 0], quaternion_wxyz: [1, 0, 0, 0]", ""},
     "tool.left",
     "not both"},
    // Camera intrinsics (the writer puts left first).
    {"IntrinsicsFractionalImage",
     {"camera_intrinsics:", "image_px: [640, 480]", "image_px: [640.5, 480]", ""},
     "camera_intrinsics.left.image_px",
     "whole"},
    {"IntrinsicsTinyImage",
     {"camera_intrinsics:", "image_px: [640, 480]", "image_px: [8, 480]", ""},
     "camera_intrinsics.left.image_px",
     "16..8192"},
    {"IntrinsicsZeroFocal",
     {"camera_intrinsics:", "focal_px: [550, 550]", "focal_px: [0, 550]", ""},
     "camera_intrinsics.left.focal_px",
     "positive"},
    {"IntrinsicsPrincipalOutside",
     {"camera_intrinsics:", "principal_px: [319.5, 239.5]", "principal_px: [700, 239.5]", ""},
     "camera_intrinsics.left.principal_px",
     "inside"},
    {"IntrinsicsFourDistortion",
     {"camera_intrinsics:", "distortion: [0, 0, 0, 0, 0]", "distortion: [0, 0, 0, 0]", ""},
     "camera_intrinsics.left.distortion",
     "5 numbers"},
    {"IntrinsicsUnknownKey",
     {"camera_intrinsics:", "focal_px:", "focal:", ""},
     "camera_intrinsics.left.focal",
     "unknown"},
    {"IntrinsicsMissingSide",
     {"camera_intrinsics:", "  right: {", "  centre: {", ""},
     "camera_intrinsics.centre",
     "unknown"},
};

// The camera intrinsics are optional: a robot file without them gets the default wrist camera;
// given, they are read as written (both arms may differ).
TEST(RobotYaml, CameraIntrinsicsAreOptionalAndPerArm) {
  std::string text = robot_to_yaml(control::sda10_params());
  const auto at = text.find("camera_intrinsics:");
  ASSERT_NE(at, std::string::npos);
  const RobotModelParams without = parse_robot_yaml(text.substr(0, at), "no_intrinsics.yaml");
  for (const auto& K : without.camera_intrinsics) {
    EXPECT_EQ(K.width_px, 640);
    EXPECT_EQ(K.fx_px, 550.0);
  }
  control::RobotModelParams p = control::sda10_params();
  p.camera_intrinsics[1].width_px = 1280;
  p.camera_intrinsics[1].height_px = 720;
  p.camera_intrinsics[1].fx_px = 910.25;
  p.camera_intrinsics[1].cx_px = 640.5;
  p.camera_intrinsics[1].distortion = {-0.1, 0.02, 0.001, -0.002, 0.0};
  const RobotModelParams back = parse_robot_yaml(robot_to_yaml(p), "per_arm.yaml");
  expect_params_near(back, p, 0.0, 1e-14);
  EXPECT_EQ(back.camera_intrinsics[0].width_px, 640);
  EXPECT_EQ(back.camera_intrinsics[1].width_px, 1280);
  EXPECT_EQ(control::DualArmModel(back).camera_intrinsics(Arm::kRight).fx_px, 910.25);
}

class BadRobotYaml : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadRobotYaml, IsRejectedNamingFileAndField) {
  const BadCase& c = GetParam();
  const std::string text = apply(robot_to_yaml(control::sda10_params()), c.edit);
  ASSERT_FALSE(::testing::Test::HasFailure());
  try {
    (void)parse_robot_yaml(text, "robot.yaml");
    FAIL() << "accepted:\n" << text;
  } catch (const ConfigLoadError& e) {
    EXPECT_EQ(e.file(), "robot.yaml");
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(e.reason().find(c.reason_contains), std::string::npos) << e.what();
    const std::string prefix = c.field.empty() ? "robot.yaml: " : "robot.yaml: " + c.field + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0U) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRule, BadRobotYaml, ::testing::ValuesIn(kBadRobotCases),
                         [](const auto& test_info) { return test_info.param.name; });

TEST(RobotYaml, ErrorsGiveTheLine) {
  const std::string base = robot_to_yaml(control::sda10_params());
  const std::string text = apply(base, {kLeftU, "axis: [0, 0, 1]", "axis: [0, 0, 0.5]", ""});
  const auto line = 1 + std::count(text.begin(),
                                   text.begin() + static_cast<std::ptrdiff_t>(text.find("axis: [0, 0, 0.5]")), '\n');
  try {
    (void)parse_robot_yaml(text, "robot.yaml");
    FAIL();
  } catch (const ConfigLoadError& e) {
    EXPECT_EQ(std::string(e.what()), "robot.yaml: joints[4].axis: axis is not a unit vector (|h| = 0.500000) (line " +
                                         std::to_string(line) + ")");
  }
}

// ---------------------------------------------------------------------------------------------
// Targets.

TEST(TargetFile, DefaultIsHomeToolPosesMovedForwardAndUp) {
  const TargetPair target = load_target_file(source_path("config/targets/default.yaml"));
  const control::DualArmModel model(control::sda10_params());
  control::KinematicsData data;
  control::forward_kinematics(model, model.q_home(), data);
  for (Arm arm : kArms) {
    SCOPED_TRACE(control::arm_name(arm));
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    EXPECT_LE(max_abs(target.X_BT[a].p - (data.X_BT[a].p + Vector3d(0.06, 0.0, 0.10))), 1e-9);
    EXPECT_LE(max_abs(target.X_BT[a].R - data.X_BT[a].R), 1e-12);
  }
}

const std::string kGoodTarget =
    "left:\n"
    "  position: [0.8, 0.2, 1.3]\n"
    "  rpy_deg: [-90, 0, 180]\n"
    "right:\n"
    "  position: [0.8, -0.2, 1.3]\n"
    "  quaternion_wxyz: [0, 0, 0.7071067811865476, 0.7071067811865476]\n";

TEST(TargetYaml, RpyAndQuaternionFormsAgree) {
  const TargetPair t = parse_target_yaml(kGoodTarget, "target.yaml");
  Matrix3d left, right;
  left << -1, 0, 0, 0, 0, -1, 0, -1, 0;
  right << -1, 0, 0, 0, 0, 1, 0, 1, 0;
  EXPECT_LE(max_abs(t.X_BT[0].R - left), 1e-15);
  EXPECT_LE(max_abs(t.X_BT[1].R - right), 1e-15);
  EXPECT_LE(max_abs(t.X_BT[0].p - Vector3d(0.8, 0.2, 1.3)), 0.0);
  EXPECT_LE(max_abs(t.X_BT[1].p - Vector3d(0.8, -0.2, 1.3)), 0.0);
}

const std::vector<BadCase> kBadTargetCases = {
    {"YamlSyntax", {"", "[0.8, 0.2, 1.3]", "[0.8, 0.2, 1.3", ""}, "", "line"},
    {"TopLevelIsASequence", {"", "", "[1, 2]\n", ""}, "", "mapping"},
    {"MissingSide", {"", "right:", "", "QQQ"}, "right", "missing"},
    {"UnknownSide", {"", "right:", "rihgt:", ""}, "rihgt", "unknown"},
    {"UnknownPoseKey", {"", "rpy_deg:", "orientation:", ""}, "left.orientation", "unknown"},
    {"MissingPosition", {"", "  position: [0.8, 0.2, 1.3]\n", "", ""}, "left.position", "missing"},
    {"MissingRotation", {"", "  rpy_deg: [-90, 0, 180]\n", "", ""}, "left", "rotation"},
    {"TwoElementPosition", {"", "[0.8, 0.2, 1.3]", "[0.8, 0.2]", ""}, "left.position", "3"},
    {"StringInPosition", {"", "[0.8, -0.2, 1.3]", "[0.8, minus, 1.3]", ""}, "right.position[1]", "number"},
    {"NanInRpy", {"", "[-90, 0, 180]", "[-90, 0, .NaN]", ""}, "left.rpy_deg[2]", "finite"},
    {"NonUnitQuaternion",
     {"", "[0, 0, 0.7071067811865476, 0.7071067811865476]", "[0, 0, 0.7, 0.7]", ""},
     "right.quaternion_wxyz",
     "unit quaternion"},
    {"BothRotations",
     {"", "  rpy_deg: [-90, 0, 180]\n",
      "  rpy_deg: [-90, 0, 180]\n  quaternion_wxyz: [0, 0, 0.7071067811865476, -0.7071067811865476]\n", ""},
     "left",
     "not both"},
};

class BadTargetYaml : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadTargetYaml, IsRejectedNamingFileAndField) {
  const BadCase& c = GetParam();
  const std::string text = apply(kGoodTarget + "QQQ: 0\n", c.edit);
  ASSERT_FALSE(::testing::Test::HasFailure());
  // "QQQ" only marks the end of the document for edits; remove the marker line if still there.
  const std::string clean = text.substr(0, text.find("QQQ"));
  try {
    (void)parse_target_yaml(clean, "target.yaml");
    FAIL() << "accepted:\n" << clean;
  } catch (const ConfigLoadError& e) {
    EXPECT_EQ(e.file(), "target.yaml");
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(e.reason().find(c.reason_contains), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRule, BadTargetYaml, ::testing::ValuesIn(kBadTargetCases),
                         [](const auto& test_info) { return test_info.param.name; });

// ---------------------------------------------------------------------------------------------
// Files.

TEST(Files, MissingFileIsNamed) {
  const std::string path = "/nonexistent/dualarm/robot.yaml";
  for (int kind = 0; kind < 2; ++kind) {
    try {
      if (kind == 0) (void)load_robot_file(path);
      else (void)load_target_file(path);
      FAIL() << "no error for a missing file";
    } catch (const ConfigLoadError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.field(), "");
      EXPECT_EQ(std::string(e.what()), path + ": cannot open file (no such file)");
    }
  }
}

TEST(Files, DirectoryIsRejected) { EXPECT_THROW((void)load_robot_file(source_path("config")), ConfigLoadError); }

TEST(Files, ErrorsInAFileNameItsPath) {
  const auto path = (std::filesystem::temp_directory_path() /
                     ("dualarm_test_robot_" + std::to_string(::getpid()) + ".yaml"))
                        .string();
  {
    std::ofstream out(path);
    out << apply(robot_to_yaml(control::sda10_params()),
                 {kLeftU, "velocity_limit_deg_s: 170", "velocity_limit_deg_s: -1", ""});
  }
  try {
    (void)load_robot_file(path);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigLoadError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.field(), "joints[4].velocity_limit_deg_s");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace dualarm::config
