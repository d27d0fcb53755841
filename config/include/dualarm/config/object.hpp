#pragma once
/// @file The objects the robot squeezes (paper Table I, Fig. 15, Fig. 16): plain parameter sets,
/// the five built-ins, the extra loads of Sec. VI.B (a 2.3 kg plate fixed off centre, a 0.9 kg
/// ball rolling loose inside), YAML object files and their validation. docs/grasp-physics.md.
///
/// Object frame O: origin at the geometric centre of the container, z_O up when the object
/// stands on its support, y_O the squeeze axis: contact 0 (the LEFT pad's) lies on the +y_O
/// side, contact 1 (the RIGHT pad's) on the -y_O side, x_O completes the right-handed frame.
/// Built-ins are defined in this frame; a file may use any frame as long as it is consistent.
///
/// Start-up only: built_in_object(), load_object_file() and object_to_yaml() allocate and throw.
/// The two curve accessors are real-time safe.

#include <dualarm/config/load_error.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace dualarm::config {

/// Largest number of points in a StiffnessCurve.
inline constexpr std::size_t kMaxCurvePoints = 16;
/// Largest number of support points of an object.
inline constexpr std::size_t kMaxSupportPoints = 4;

/// Normal force of one contact surface [N] against penetration [m] (paper Fig. 16): a monotone
/// piecewise-linear table through (0, 0), extrapolated linearly with the last segment's slope.
struct StiffnessCurve {
  std::array<double, kMaxCurvePoints> x_m{};  ///< penetrations [m]: x_m[0] = 0, strictly increasing
  std::array<double, kMaxCurvePoints> f_n{};  ///< forces [N]: f_n[0] = 0, non-decreasing
  std::size_t num_points = 0;                 ///< points used, in [2, kMaxCurvePoints]

  /// F(x) [N]: 0 for x <= 0, linear interpolation inside the table, the last segment's slope past
  /// its end. @pre the curve passes validate(). @note Real-time safe: no allocation, no throw.
  [[nodiscard]] double force_n(double penetration_m) const noexcept;
  /// dF/dx [N/m] at x: 0 for x < 0, else the slope of the segment that holds x (the right one at
  /// a breakpoint). @note Real-time safe: no allocation, no throw.
  [[nodiscard]] double stiffness_n_m(double penetration_m) const noexcept;
  /// Appends a point (start-up helper). @throws std::length_error past kMaxCurvePoints.
  void push_back(double penetration_m, double force_n);
};

/// One contact surface, seen as a plane: a point on it and its unit outward normal, both in O.
struct ContactPlane {
  control::Vector3d p_O = control::Vector3d::Zero();   ///< contact point on the surface [m]
  control::Vector3d n_O = control::Vector3d::UnitY();  ///< unit outward normal
};

/// A load fixed to the object (e.g. the 2.3 kg plate): a point mass, folded into the object's
/// mass, centre of mass and inertia by composite_inertia().
struct FixedMass {
  double mass_kg = 0.0;                               ///< [kg], > 0
  control::Vector3d p_O = control::Vector3d::Zero();  ///< its position in O [m]
};

/// A load free to move inside the container along one axis (e.g. the 0.9 kg medicine ball): a
/// point mass on the line p_O + s axis_O, |s| <= half_travel_m, stopped by compliant walls.
struct SlidingMass {
  double mass_kg = 0.0;                                   ///< [kg], > 0
  control::Vector3d axis_O = control::Vector3d::UnitY();  ///< unit direction of travel in O
  control::Vector3d p_O = control::Vector3d::Zero();      ///< centre of its travel in O [m]
  double half_travel_m = 0.0;                             ///< free travel either side of p_O [m], > 0
  double wall_stiffness_n_m = 2e4;                        ///< wall contact stiffness [N/m], > 0
  double restitution = 0.3;                               ///< coefficient of restitution of a wall impact, in (0, 1]
  double damping_n_s_m = 0.5;                             ///< viscous rolling resistance along the axis [N s/m], >= 0
};

/// Everything that defines an object. Units in the names; checked by validate().
struct ObjectParams {
  std::string name;      ///< identifier, e.g. "cardboard_box"
  double mass_kg = 0.0;  ///< the container's own mass (extra loads excluded) [kg]
  /// Inertia about the centre of mass, in O [kg m^2]; symmetric positive definite.
  control::Matrix3d I_Cm_O = control::Matrix3d::Identity() * 1e-2;
  control::Vector3d p_OCm_O = control::Vector3d::Zero();  ///< centre of mass in O [m]
  std::array<ContactPlane, 2> contacts{};                 ///< index 0: the left pad's, 1: the right pad's
  /// Normal force vs penetration of each contact. Optional in a data sheet (the controller runs
  /// without it, with the configured squeeze gain uncapped); the simulator's contacts need it.
  std::optional<StiffnessCurve> stiffness;
  double damping_n_s_m = 20.0;  ///< normal damping of each pad contact [N s/m]
  /// Coulomb coefficient pad-object, > 0. Optional in a data sheet; the simulator needs it.
  std::optional<double> friction_mu;
  double pad_radius_m = 0.03;  ///< pad disc radius (torsion, tilt resistance) [m]
  /// Points of the object that rest on the table, in O [m] (the lowest of them touch the table).
  std::array<control::Vector3d, kMaxSupportPoints> support_points_O{};
  std::size_t num_support_points = 0;       ///< in [1, kMaxSupportPoints]
  std::optional<FixedMass> fixed_mass;      ///< e.g. with_plate()
  std::optional<SlidingMass> sliding_mass;  ///< e.g. with_loose_ball()
};

/// The rigid body the physics integrates: the container plus its fixed mass.
struct RigidBodyInertia {
  double mass_kg = 0.0;
  control::Vector3d p_OCm_O = control::Vector3d::Zero();     ///< composite COM in O [m]
  control::Matrix3d I_Cm_O = control::Matrix3d::Identity();  ///< about the composite COM, in O
};

/// Mass, COM and inertia of the container with `fixed_mass` folded in (a point mass: parallel-axis
/// theorem). The sliding mass is not included (it is a body of its own).
[[nodiscard]] RigidBodyInertia composite_inertia(const ObjectParams& params) noexcept;

/// Distance between the two contact points |p_O[0] - p_O[1]| [m] (Table I's column).
[[nodiscard]] double contact_distance_m(const ObjectParams& params) noexcept;

/// Checks every field: non-empty name; finite numbers; mass > 0; inertia symmetric (1e-9) and
/// positive definite satisfying the triangle inequality; unit normals (1e-6); the two contact
/// points distinct; curve with 2..16 points, starting at (0, 0), x strictly increasing, F
/// non-decreasing and a positive last slope; damping >= 0; friction_mu > 0; pad_radius_m > 0;
/// 1..4 support points; a fixed mass with mass > 0; a sliding mass with mass > 0, unit axis,
/// half travel > 0, wall stiffness > 0, restitution in (0, 1], damping >= 0.
/// @return the first error, its field named as in the YAML format (e.g. "contacts.left.normal",
/// "stiffness_curve[3]", "sliding_mass.axis"), or nothing when valid.
[[nodiscard]] std::optional<control::ConfigError> validate(const ObjectParams& params);

/// Names of the built-in objects, in Table I's order.
[[nodiscard]] const std::vector<std::string>& built_in_object_names();

/// A built-in object of Table I: "cardboard_box", "plastic_tub", "large_ball", "cooler",
/// "plastic_bucket". Numbers and assumptions: docs/grasp-physics.md.
/// @throws std::invalid_argument for an unknown name.
[[nodiscard]] ObjectParams built_in_object(const std::string& name);

/// `obj` with the 2.3 kg metal plate of Sec. VI.B fixed to its bottom, 8 cm toward the left
/// contact (centre of mass off centre). Name gets "_with_plate".
[[nodiscard]] ObjectParams with_plate(const ObjectParams& obj);

/// `obj` with the 0.9 kg medicine ball (diameter 0.16 m) of Sec. VI.B loose inside, rolling on the
/// bottom along the squeeze axis y_O between the walls. Name gets "_with_loose_ball".
/// @throws std::invalid_argument when the container is too narrow for the ball.
[[nodiscard]] ObjectParams with_loose_ball(const ObjectParams& obj);

/// Reads and validates an object file (format: docs/grasp-physics.md, example
/// config/objects/example.yaml). Unknown or duplicate keys, quoted or non-finite numbers, wrong
/// sizes and everything validate() rejects are errors.
/// @throws ConfigLoadError (a std::runtime_error) "<file>: <field>: <reason> (line N)", field empty
/// for whole-file problems (config/yaml_fields.hpp).
[[nodiscard]] ObjectParams load_object_file(const std::string& path);

/// As load_object_file() on the text of a file; `file_name_for_errors` labels the errors.
[[nodiscard]] ObjectParams parse_object_yaml(const std::string& text, const std::string& file_name_for_errors);

/// `params` in the object-file format, numbers in the shortest form that parses back to the
/// identical double (so parse_object_yaml(object_to_yaml(p)) == p exactly).
/// @pre validate(params) passes.
[[nodiscard]] std::string object_to_yaml(const ObjectParams& params);

/// Exact field-by-field equality (for tests of the file round trip).
[[nodiscard]] bool operator==(const ObjectParams& a, const ObjectParams& b) noexcept;

}  // namespace dualarm::config
