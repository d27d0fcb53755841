#include <dualarm/config/object.hpp>

#include <dualarm/config/yaml_fields.hpp>

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace dualarm::config {

using control::ConfigError;
using control::Matrix3d;
using control::Vector3d;

// ---------------------------------------------------------------------------------------------
// StiffnessCurve

double StiffnessCurve::force_n(double penetration_m) const noexcept {
  if (!(penetration_m > 0.0) || num_points < 2) return 0.0;
  const std::size_t last = num_points - 1;
  std::size_t k = 1;  // segment [k-1, k]
  while (k < last && penetration_m > x_m[k]) ++k;
  const double slope = (f_n[k] - f_n[k - 1]) / (x_m[k] - x_m[k - 1]);
  return f_n[k - 1] + slope * (penetration_m - x_m[k - 1]);
}

double StiffnessCurve::stiffness_n_m(double penetration_m) const noexcept {
  if (penetration_m < 0.0 || num_points < 2) return 0.0;
  const std::size_t last = num_points - 1;
  std::size_t k = 1;
  while (k < last && penetration_m >= x_m[k]) ++k;
  return (f_n[k] - f_n[k - 1]) / (x_m[k] - x_m[k - 1]);
}

void StiffnessCurve::push_back(double penetration_m, double force) {
  if (num_points >= kMaxCurvePoints) throw std::length_error("StiffnessCurve: more than 16 points");
  x_m[num_points] = penetration_m;
  f_n[num_points] = force;
  ++num_points;
}

// ---------------------------------------------------------------------------------------------
// Mass properties

RigidBodyInertia composite_inertia(const ObjectParams& params) noexcept {
  RigidBodyInertia out{params.mass_kg, params.p_OCm_O, params.I_Cm_O};
  if (!params.fixed_mass) return out;
  const double m1 = params.mass_kg;
  const double m2 = params.fixed_mass->mass_kg;
  const Vector3d& c1 = params.p_OCm_O;
  const Vector3d& c2 = params.fixed_mass->p_O;
  out.mass_kg = m1 + m2;
  out.p_OCm_O = (m1 * c1 + m2 * c2) / out.mass_kg;
  // Parallel-axis theorem: I_about_C = I_Cm + m (|d|^2 1 - d d^T), d from C to the mass.
  const auto shift = [](double m, const Vector3d& d) -> Matrix3d {
    return m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  };
  out.I_Cm_O = params.I_Cm_O + shift(m1, c1 - out.p_OCm_O) + shift(m2, c2 - out.p_OCm_O);
  return out;
}

double contact_distance_m(const ObjectParams& params) noexcept {
  return (params.contacts[0].p_O - params.contacts[1].p_O).norm();
}

// ---------------------------------------------------------------------------------------------
// Validation

namespace {

constexpr double kUnitTolerance = 1e-6;

bool finite(const Vector3d& v) { return v.allFinite(); }

std::optional<ConfigError> error(std::string field, std::string message) {
  return ConfigError{std::move(field), std::move(message)};
}

std::optional<ConfigError> check_positive(const std::string& field, double v) {
  if (!std::isfinite(v)) return error(field, "must be finite");
  if (!(v > 0.0)) return error(field, "must be > 0");
  return std::nullopt;
}

std::optional<ConfigError> check_non_negative(const std::string& field, double v) {
  if (!std::isfinite(v)) return error(field, "must be finite");
  if (v < 0.0) return error(field, "must be >= 0");
  return std::nullopt;
}

std::optional<ConfigError> check_unit(const std::string& field, const Vector3d& v) {
  if (!finite(v)) return error(field, "must be finite");
  if (std::abs(v.norm() - 1.0) > kUnitTolerance)
    return error(field, "must be a unit vector (|v| = " + std::to_string(v.norm()) + ")");
  return std::nullopt;
}

constexpr std::array<const char*, 2> kContactNames{"left", "right"};

}  // namespace

std::optional<ConfigError> validate(const ObjectParams& p) {
  if (p.name.empty()) return error("name", "must not be empty");
  if (auto e = check_positive("mass_kg", p.mass_kg)) return e;
  if (!p.I_Cm_O.allFinite()) return error("inertia_kg_m2", "must be finite");
  if ((p.I_Cm_O - p.I_Cm_O.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + p.I_Cm_O.norm()))
    return error("inertia_kg_m2", "must be symmetric");
  {
    const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(p.I_Cm_O);
    const Vector3d l = eig.eigenvalues();
    if (!(l.minCoeff() > 0.0)) return error("inertia_kg_m2", "must be positive definite");
    const double tol = 1e-9 * l.sum();
    if (l[0] + l[1] < l[2] - tol || l[0] + l[2] < l[1] - tol || l[1] + l[2] < l[0] - tol)
      return error("inertia_kg_m2", "principal moments violate the triangle inequality");
  }
  if (!finite(p.p_OCm_O)) return error("com_m", "must be finite");
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string base = std::string("contacts.") + kContactNames[i];
    if (!finite(p.contacts[i].p_O)) return error(base + ".point_m", "must be finite");
    if (auto e = check_unit(base + ".normal", p.contacts[i].n_O)) return e;
  }
  if (!(contact_distance_m(p) > 1e-3))
    return error("contacts.right.point_m", "must be at least 1 mm from the left contact point");
  if (p.contacts[0].n_O.dot(p.contacts[1].n_O) > 0.0)
    return error("contacts.right.normal", "must face away from the left contact's normal");
  if (p.stiffness) {
    const StiffnessCurve& c = *p.stiffness;
    if (c.num_points < 2 || c.num_points > kMaxCurvePoints) return error("stiffness_curve", "must have 2 to 16 points");
    for (std::size_t k = 0; k < c.num_points; ++k) {
      const std::string field = "stiffness_curve[" + std::to_string(k) + "]";
      if (!std::isfinite(c.x_m[k]) || !std::isfinite(c.f_n[k])) return error(field, "must be finite");
      if (k == 0 && (c.x_m[0] != 0.0 || c.f_n[0] != 0.0)) return error(field, "must be [0, 0]");
      if (k > 0 && !(c.x_m[k] > c.x_m[k - 1])) return error(field, "penetrations must increase strictly");
      if (k > 0 && c.f_n[k] < c.f_n[k - 1]) return error(field, "forces must not decrease");
    }
    const std::size_t l = c.num_points - 1;
    if (!(c.f_n[l] > c.f_n[l - 1]))
      return error("stiffness_curve[" + std::to_string(l) + "]", "the last segment must have a positive slope");
  }
  if (auto e = check_non_negative("damping_n_s_m", p.damping_n_s_m)) return e;
  if (p.friction_mu)
    if (auto e = check_positive("friction_mu", *p.friction_mu)) return e;
  if (auto e = check_positive("pad_radius_m", p.pad_radius_m)) return e;
  if (p.num_support_points < 1 || p.num_support_points > kMaxSupportPoints)
    return error("support_points_m", "must have 1 to 4 points");
  for (std::size_t k = 0; k < p.num_support_points; ++k)
    if (!finite(p.support_points_O[k])) return error("support_points_m[" + std::to_string(k) + "]", "must be finite");
  if (p.fixed_mass) {
    if (auto e = check_positive("fixed_mass.mass_kg", p.fixed_mass->mass_kg)) return e;
    if (!finite(p.fixed_mass->p_O)) return error("fixed_mass.position_m", "must be finite");
  }
  if (p.sliding_mass) {
    const SlidingMass& s = *p.sliding_mass;
    if (auto e = check_positive("sliding_mass.mass_kg", s.mass_kg)) return e;
    if (auto e = check_unit("sliding_mass.axis", s.axis_O)) return e;
    if (!finite(s.p_O)) return error("sliding_mass.center_m", "must be finite");
    if (auto e = check_positive("sliding_mass.half_travel_m", s.half_travel_m)) return e;
    if (auto e = check_positive("sliding_mass.wall_stiffness_n_m", s.wall_stiffness_n_m)) return e;
    if (!std::isfinite(s.restitution) || !(s.restitution > 0.0) || s.restitution > 1.0)
      return error("sliding_mass.restitution", "must be in (0, 1]");
    if (auto e = check_non_negative("sliding_mass.damping_n_s_m", s.damping_n_s_m)) return e;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Built-in objects

namespace {

double deg(double d) { return d * std::numbers::pi / 180.0; }

// Inertia about the centre of a thin-walled closed box of outer size a x b x c (x, y, z) whose
// mass is spread over the six faces in proportion to their areas. `open_top` drops the +z face.
Matrix3d box_shell_inertia(double m, double a, double b, double c, bool open_top) {
  const double ax = b * c, ay = a * c, az = a * b;
  const double area = 2 * ax + 2 * ay + (open_top ? 1.0 : 2.0) * az;
  const double mx = m * ax / area, my = m * ay / area, mz = m * az / area;
  Matrix3d I = Matrix3d::Zero();
  // Two faces normal to x at x = +-a/2 (plates b x c).
  I(0, 0) += 2 * mx * (b * b + c * c) / 12;
  I(1, 1) += 2 * mx * (c * c / 12 + a * a / 4);
  I(2, 2) += 2 * mx * (b * b / 12 + a * a / 4);
  // Two faces normal to y.
  I(1, 1) += 2 * my * (a * a + c * c) / 12;
  I(0, 0) += 2 * my * (c * c / 12 + b * b / 4);
  I(2, 2) += 2 * my * (a * a / 12 + b * b / 4);
  // Faces normal to z (the open top missing; COM shift ignored, small for these containers).
  const double nz = open_top ? 1.0 : 2.0;
  I(2, 2) += nz * mz * (a * a + b * b) / 12;
  I(0, 0) += nz * mz * (b * b / 12 + c * c / 4);
  I(1, 1) += nz * mz * (a * a / 12 + c * c / 4);
  return I;
}

// Four support points at the corners (+-hx, +-hy) of the bottom z = z_bottom.
void corner_supports(ObjectParams& p, double hx, double hy, double z_bottom) {
  p.num_support_points = 4;
  p.support_points_O = {Vector3d(hx, hy, z_bottom), Vector3d(-hx, hy, z_bottom), Vector3d(-hx, -hy, z_bottom),
                        Vector3d(hx, -hy, z_bottom)};
}

StiffnessCurve curve(std::initializer_list<std::pair<double, double>> points) {
  StiffnessCurve c;
  for (const auto& [x, f] : points) c.push_back(x, f);
  return c;
}

// Contacts on the +-y_O walls at height z; each outward normal tilted down by `taper_rad` (a
// container wider at the top) and the left one also turned by `yaw_left_rad` about z_O.
void side_contacts(ObjectParams& p, double distance_m, double z, double taper_rad, double yaw_left_rad) {
  const double h = distance_m / 2;
  const Vector3d n_left(0.0, std::cos(taper_rad), -std::sin(taper_rad));
  const Vector3d n_right(0.0, -std::cos(taper_rad), -std::sin(taper_rad));
  p.contacts[0] = {Vector3d(0, h, z), Eigen::AngleAxisd(yaw_left_rad, Vector3d::UnitZ()) * n_left};
  p.contacts[1] = {Vector3d(0, -h, z), n_right};
}

ObjectParams cardboard_box() {
  ObjectParams p;
  p.name = "cardboard_box";
  p.mass_kg = 0.506;
  const double a = 0.30, b = 0.353, c = 0.25;
  p.I_Cm_O = box_shell_inertia(p.mass_kg, a, b, c, false);
  side_contacts(p, 0.353, 0.0, 0.0, 0.0);
  p.stiffness = curve({{0, 0},
                       {0.002, 8},
                       {0.004, 18},
                       {0.006, 30},
                       {0.008, 45},
                       {0.010, 65},
                       {0.012, 90},
                       {0.015, 135},
                       {0.018, 185}});
  p.damping_n_s_m = 40;
  p.friction_mu = 0.8;
  corner_supports(p, 0.13, 0.16, -c / 2);
  return p;
}

ObjectParams plastic_tub() {
  ObjectParams p;
  p.name = "plastic_tub";
  p.mass_kg = 0.622;
  const double a = 0.30, b = 0.355, c = 0.20;
  p.I_Cm_O = box_shell_inertia(p.mass_kg, a, b, c, true);
  side_contacts(p, 0.355, 0.0, deg(5.0), 0.0);  // tapered walls: not parallel
  p.stiffness = curve(
      {{0, 0}, {0.002, 10}, {0.004, 25}, {0.006, 45}, {0.008, 70}, {0.010, 100}, {0.012, 135}, {0.014, 175}});
  p.damping_n_s_m = 40;
  p.friction_mu = 0.6;
  corner_supports(p, 0.12, 0.14, -c / 2);
  return p;
}

ObjectParams large_ball() {
  ObjectParams p;
  p.name = "large_ball";
  p.mass_kg = 0.167;
  const double r = 0.334 / 2;
  p.I_Cm_O = Matrix3d::Identity() * (2.0 / 3.0 * p.mass_kg * r * r);  // thin spherical shell
  side_contacts(p, 0.334, 0.0, 0.0, 0.0);  // a curved surface, modelled as a plane + soft curve
  p.stiffness = curve({{0, 0}, {0.004, 8}, {0.008, 20}, {0.012, 38}, {0.016, 65}, {0.020, 100}});
  p.damping_n_s_m = 10;
  p.friction_mu = 0.9;
  corner_supports(p, 0.03, 0.03, -r);  // the flattened patch it stands on
  return p;
}

ObjectParams cooler() {
  ObjectParams p;
  p.name = "cooler";
  p.mass_kg = 1.34;
  const double a = 0.40, b = 0.32, c = 0.30;
  p.I_Cm_O = box_shell_inertia(p.mass_kg, a, b, c, false);
  side_contacts(p, 0.320, 0.0, 0.0, 0.0);
  p.stiffness = curve({{0, 0}, {0.0005, 10}, {0.001, 25}, {0.002, 60}, {0.003, 105}, {0.004, 155}, {0.005, 210}});
  p.damping_n_s_m = 150;
  p.friction_mu = 0.6;
  corner_supports(p, 0.18, 0.14, -c / 2);
  return p;
}

ObjectParams plastic_bucket() {
  ObjectParams p;
  p.name = "plastic_bucket";
  p.mass_kg = 1.08;
  const double r = 0.18, h = 0.30;
  // Thin open cylindrical shell of mean radius r (the bottom disc neglected).
  p.I_Cm_O = Matrix3d::Zero();
  p.I_Cm_O(0, 0) = p.I_Cm_O(1, 1) = p.mass_kg * (r * r / 2 + h * h / 12);
  p.I_Cm_O(2, 2) = p.mass_kg * r * r;
  // Tapered wall (4 deg) and a curved surface whose local normal at the left pad is turned 3 deg.
  side_contacts(p, 0.360, 0.0, deg(4.0), deg(3.0));
  p.stiffness = curve({{0, 0}, {0.001, 8}, {0.002, 20}, {0.004, 50}, {0.006, 90}, {0.008, 140}, {0.010, 200}});
  p.damping_n_s_m = 80;
  p.friction_mu = 0.6;
  corner_supports(p, 0.10, 0.10, -h / 2);
  return p;
}

double lowest_support_z(const ObjectParams& p) {
  double z = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < p.num_support_points; ++k) z = std::min(z, p.support_points_O[k].z());
  return z;
}

}  // namespace

const std::vector<std::string>& built_in_object_names() {
  static const std::vector<std::string> names{"cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"};
  return names;
}

ObjectParams built_in_object(const std::string& name) {
  if (name == "cardboard_box") return cardboard_box();
  if (name == "plastic_tub") return plastic_tub();
  if (name == "large_ball") return large_ball();
  if (name == "cooler") return cooler();
  if (name == "plastic_bucket") return plastic_bucket();
  throw std::invalid_argument("unknown built-in object '" + name +
                              "' (known: cardboard_box, plastic_tub, large_ball, cooler, "
                              "plastic_bucket)");
}

ObjectParams with_plate(const ObjectParams& obj) {
  ObjectParams p = obj;
  p.name = obj.name + "_with_plate";
  const Vector3d toward_left = (obj.contacts[0].p_O - obj.contacts[1].p_O).normalized();
  const Vector3d centre = 0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O);
  Vector3d pos = centre + 0.08 * toward_left;
  pos.z() = lowest_support_z(obj) + 0.005;  // a 1 cm plate lying on the bottom
  p.fixed_mass = FixedMass{2.3, pos};
  return p;
}

ObjectParams with_loose_ball(const ObjectParams& obj) {
  constexpr double kBallDiameter = 0.16, kWall = 0.005;
  ObjectParams p = obj;
  p.name = obj.name + "_with_loose_ball";
  const Vector3d axis = (obj.contacts[0].p_O - obj.contacts[1].p_O).normalized();
  const double inner = contact_distance_m(obj) - 2 * kWall;
  const double half_travel = (inner - kBallDiameter) / 2;
  if (half_travel < 0.005)
    throw std::invalid_argument("with_loose_ball: '" + obj.name + "' is too narrow for the ball");
  SlidingMass s;
  s.mass_kg = 0.9;
  s.axis_O = axis;
  s.p_O = 0.5 * (obj.contacts[0].p_O + obj.contacts[1].p_O);
  s.p_O.z() = lowest_support_z(obj) + kWall + kBallDiameter / 2;
  s.half_travel_m = half_travel;
  s.wall_stiffness_n_m = 2e4;
  s.restitution = 0.3;
  s.damping_n_s_m = 0.5;
  p.sliding_mass = s;
  return p;
}

bool operator==(const ObjectParams& a, const ObjectParams& b) noexcept {
  if (a.name != b.name || a.mass_kg != b.mass_kg || a.I_Cm_O != b.I_Cm_O || a.p_OCm_O != b.p_OCm_O ||
      a.damping_n_s_m != b.damping_n_s_m || a.friction_mu != b.friction_mu || a.pad_radius_m != b.pad_radius_m ||
      a.num_support_points != b.num_support_points || a.stiffness.has_value() != b.stiffness.has_value())
    return false;
  if (a.stiffness && a.stiffness->num_points != b.stiffness->num_points) return false;
  for (std::size_t i = 0; i < 2; ++i)
    if (a.contacts[i].p_O != b.contacts[i].p_O || a.contacts[i].n_O != b.contacts[i].n_O) return false;
  if (a.stiffness)
    for (std::size_t k = 0; k < a.stiffness->num_points; ++k)
      if (a.stiffness->x_m[k] != b.stiffness->x_m[k] || a.stiffness->f_n[k] != b.stiffness->f_n[k]) return false;
  for (std::size_t k = 0; k < a.num_support_points; ++k)
    if (a.support_points_O[k] != b.support_points_O[k]) return false;
  if (a.fixed_mass.has_value() != b.fixed_mass.has_value()) return false;
  if (a.fixed_mass && (a.fixed_mass->mass_kg != b.fixed_mass->mass_kg || a.fixed_mass->p_O != b.fixed_mass->p_O))
    return false;
  if (a.sliding_mass.has_value() != b.sliding_mass.has_value()) return false;
  if (a.sliding_mass) {
    const SlidingMass& s = *a.sliding_mass;
    const SlidingMass& t = *b.sliding_mass;
    if (s.mass_kg != t.mass_kg || s.axis_O != t.axis_O || s.p_O != t.p_O || s.half_travel_m != t.half_travel_m ||
        s.wall_stiffness_n_m != t.wall_stiffness_n_m || s.restitution != t.restitution ||
        s.damping_n_s_m != t.damping_n_s_m)
      return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

// The YAML field reader of every dualarm file format (config/yaml_fields.hpp).
using yaml::child;
using yaml::element;
using yaml::format_number;
using yaml::format_vector;
using yaml::Parser;

}  // namespace

ObjectParams parse_object_yaml(const std::string& text, const std::string& file_name_for_errors) {
  const Parser ps(file_name_for_errors);
  const YAML::Node root = ps.load(text);
  if (!root.IsMap()) ps.fail("", "the top level must be a mapping");
  ps.expect_map(root, "",
                {"name", "mass_kg", "com_m", "inertia_kg_m2", "contacts", "stiffness_curve", "damping_n_s_m",
                 "friction_mu", "pad_radius_m", "support_points_m", "fixed_mass", "sliding_mass"});
  ObjectParams p;
  p.name = ps.text(ps.require(root, "", "name"), "name");
  p.mass_kg = ps.number(ps.require(root, "", "mass_kg"), "mass_kg");
  p.p_OCm_O = ps.vector3(ps.require(root, "", "com_m"), "com_m");
  {
    const YAML::Node n = ps.require(root, "", "inertia_kg_m2");
    ps.expect_map(n, "inertia_kg_m2", {"xx", "yy", "zz", "xy", "xz", "yz"});
    const auto get = [&](const char* k) {
      return ps.number(ps.require(n, "inertia_kg_m2", k), child("inertia_kg_m2", k));
    };
    const double xx = get("xx"), yy = get("yy"), zz = get("zz"), xy = get("xy"), xz = get("xz"), yz = get("yz");
    p.I_Cm_O << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  }
  {
    const YAML::Node n = ps.require(root, "", "contacts");
    ps.expect_map(n, "contacts", {"left", "right"});
    for (std::size_t i = 0; i < 2; ++i) {
      const std::string base = std::string("contacts.") + kContactNames[i];
      const YAML::Node c = ps.require(n, "contacts", kContactNames[i]);
      ps.expect_map(c, base, {"point_m", "normal"});
      p.contacts[i].p_O = ps.vector3(ps.require(c, base, "point_m"), child(base, "point_m"));
      p.contacts[i].n_O = ps.vector3(ps.require(c, base, "normal"), child(base, "normal"));
    }
  }
  if (root["stiffness_curve"].IsDefined()) {
    const YAML::Node n = root["stiffness_curve"];
    p.stiffness.emplace();
    if (!n.IsSequence() || n.size() < 2 || n.size() > kMaxCurvePoints)
      ps.fail("stiffness_curve", "expected a sequence of 2 to 16 [penetration_m, force_n] pairs", n.Mark());
    for (std::size_t k = 0; k < n.size(); ++k) {
      const std::string field = element("stiffness_curve", k);
      if (!n[k].IsSequence() || n[k].size() != 2) ps.fail(field, "expected [penetration_m, force_n]", n[k].Mark());
      p.stiffness->push_back(ps.number(n[k][0], element(field, 0)), ps.number(n[k][1], element(field, 1)));
    }
  }
  if (root["damping_n_s_m"].IsDefined()) p.damping_n_s_m = ps.number(root["damping_n_s_m"], "damping_n_s_m");
  if (root["friction_mu"].IsDefined()) p.friction_mu = ps.number(root["friction_mu"], "friction_mu");
  if (root["pad_radius_m"].IsDefined()) p.pad_radius_m = ps.number(root["pad_radius_m"], "pad_radius_m");
  {
    const YAML::Node n = ps.require(root, "", "support_points_m");
    if (!n.IsSequence() || n.size() < 1 || n.size() > kMaxSupportPoints)
      ps.fail("support_points_m", "expected a sequence of 1 to 4 points", n.Mark());
    p.num_support_points = n.size();
    for (std::size_t k = 0; k < n.size(); ++k) p.support_points_O[k] = ps.vector3(n[k], element("support_points_m", k));
  }
  if (const YAML::Node n = root["fixed_mass"]; n.IsDefined()) {
    ps.expect_map(n, "fixed_mass", {"mass_kg", "position_m"});
    FixedMass f;
    f.mass_kg = ps.number(ps.require(n, "fixed_mass", "mass_kg"), "fixed_mass.mass_kg");
    f.p_O = ps.vector3(ps.require(n, "fixed_mass", "position_m"), "fixed_mass.position_m");
    p.fixed_mass = f;
  }
  if (const YAML::Node n = root["sliding_mass"]; n.IsDefined()) {
    const std::string b = "sliding_mass";
    ps.expect_map(
        n, b, {"mass_kg", "axis", "center_m", "half_travel_m", "wall_stiffness_n_m", "restitution", "damping_n_s_m"});
    SlidingMass s;
    s.mass_kg = ps.number(ps.require(n, b, "mass_kg"), child(b, "mass_kg"));
    s.axis_O = ps.vector3(ps.require(n, b, "axis"), child(b, "axis"));
    s.p_O = ps.vector3(ps.require(n, b, "center_m"), child(b, "center_m"));
    s.half_travel_m = ps.number(ps.require(n, b, "half_travel_m"), child(b, "half_travel_m"));
    s.wall_stiffness_n_m = ps.number(ps.require(n, b, "wall_stiffness_n_m"), child(b, "wall_stiffness_n_m"));
    s.restitution = ps.number(ps.require(n, b, "restitution"), child(b, "restitution"));
    s.damping_n_s_m = ps.number(ps.require(n, b, "damping_n_s_m"), child(b, "damping_n_s_m"));
    p.sliding_mass = s;
  }
  if (const auto e = validate(p)) ps.fail(e->field, e->message);
  return p;
}

ObjectParams load_object_file(const std::string& path) { return parse_object_yaml(yaml::read_file(path), path); }

std::string object_to_yaml(const ObjectParams& p) {
  std::string s;
  s.append("# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's\n");
  s.append("# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].\n");
  s.append("name: ").append(p.name).append("\n");
  s.append("mass_kg: ").append(format_number(p.mass_kg)).append("\n");
  s.append("com_m: ").append(format_vector(p.p_OCm_O)).append("\n");
  const Matrix3d& I = p.I_Cm_O;
  s.append("inertia_kg_m2: {xx: ").append(format_number(I(0, 0)));
  s.append(", yy: ").append(format_number(I(1, 1)));
  s.append(", zz: ").append(format_number(I(2, 2)));
  s.append(", xy: ").append(format_number(I(0, 1)));
  s.append(", xz: ").append(format_number(I(0, 2)));
  s.append(", yz: ").append(format_number(I(1, 2))).append("}\n");
  s.append("contacts:\n");
  for (std::size_t i = 0; i < 2; ++i) {
    s.append("  ").append(kContactNames[i]).append(": {point_m: ");
    s.append(format_vector(p.contacts[i].p_O)).append(", normal: ");
    s.append(format_vector(p.contacts[i].n_O)).append("}\n");
  }
  if (p.stiffness) {
    s.append("stiffness_curve:  # [penetration_m, force_n]\n");
    for (std::size_t k = 0; k < p.stiffness->num_points; ++k) {
      s.append("  - [").append(format_number(p.stiffness->x_m[k])).append(", ");
      s.append(format_number(p.stiffness->f_n[k])).append("]\n");
    }
  }
  s.append("damping_n_s_m: ").append(format_number(p.damping_n_s_m)).append("\n");
  if (p.friction_mu) s.append("friction_mu: ").append(format_number(*p.friction_mu)).append("\n");
  s.append("pad_radius_m: ").append(format_number(p.pad_radius_m)).append("\n");
  s.append("support_points_m:\n");
  for (std::size_t k = 0; k < p.num_support_points; ++k)
    s.append("  - ").append(format_vector(p.support_points_O[k])).append("\n");
  if (p.fixed_mass) {
    s.append("fixed_mass: {mass_kg: ").append(format_number(p.fixed_mass->mass_kg));
    s.append(", position_m: ").append(format_vector(p.fixed_mass->p_O)).append("}\n");
  }
  if (p.sliding_mass) {
    const SlidingMass& m = *p.sliding_mass;
    s.append("sliding_mass:\n");
    s.append("  mass_kg: ").append(format_number(m.mass_kg)).append("\n");
    s.append("  axis: ").append(format_vector(m.axis_O)).append("\n");
    s.append("  center_m: ").append(format_vector(m.p_O)).append("\n");
    s.append("  half_travel_m: ").append(format_number(m.half_travel_m)).append("\n");
    s.append("  wall_stiffness_n_m: ").append(format_number(m.wall_stiffness_n_m)).append("\n");
    s.append("  restitution: ").append(format_number(m.restitution)).append("\n");
    s.append("  damping_n_s_m: ").append(format_number(m.damping_n_s_m)).append("\n");
  }
  return s;
}

}  // namespace dualarm::config
