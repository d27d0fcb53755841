#pragma once
/// @file Robot-model and target files (YAML) into control/'s plain structs, validated once at load.
///
/// Start-up only: these functions allocate and throw, and must never be called on the cycle.
/// Every rejection is a ConfigLoadError naming the file and the YAML path of the offending field
/// (the path the user must edit), e.g. `joints[3].axis`, `home_deg[5]`, `flange.left.rpy_deg`.
/// docs/robot-model.md documents both formats, every key and its unit.
///
/// Conventions shared by both formats:
///  - lengths are metres; every key with another unit says so (`limits_deg`, `velocity_limit_deg_s`);
///  - a pose is `{position: [x, y, z], rpy_deg: [roll, pitch, yaw]}` or
///    `{position: [x, y, z], quaternion_wxyz: [w, x, y, z]}` (exactly one of the two rotations);
///  - rpy_deg is the URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll), fixed axes x, y, z [deg];
///  - quaternion_wxyz must be unit within 1e-6 (it is then normalised, never silently otherwise);
///  - unknown and duplicate keys, quoted numbers, non-finite numbers and wrong sizes are errors.

#include <dualarm/config/load_error.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <string>

namespace dualarm::config {

/// Reads and validates a robot-model file (format: docs/robot-model.md). Checks the structure
/// (keys, types, sizes, finite numbers, unit quaternions) and then control::validate(), whose
/// field names are reported as YAML paths.
/// @throws ConfigLoadError naming `path` (also when the file cannot be read).
[[nodiscard]] control::RobotModelParams load_robot_file(const std::string& path);

/// As load_robot_file() on the text of a file; `file_name_for_errors` only labels the errors.
/// @throws ConfigLoadError
[[nodiscard]] control::RobotModelParams parse_robot_yaml(const std::string& text,
                                                         const std::string& file_name_for_errors);

/// Writes `params` in the robot-model format (with a one-line header comment). Lengths are written
/// in the shortest form that parses back to the identical double; angles [rad] as the shortest
/// degree value that converts back to the identical double where one exists (every angle that is
/// a decimal number of degrees, as in the built-in SDA10), else to the nearest one (1 ulp off);
/// rotations as rpy_deg with the fewest decimals that reproduce the matrix within 1e-14, or as
/// quaternion_wxyz where no rpy triple does (near gimbal lock).
/// @pre control::validate(params) passes; parse_robot_yaml() of the result then gives `params`
/// back to those tolerances.
[[nodiscard]] std::string robot_to_yaml(const control::RobotModelParams& params);

/// A pair of tool (contact pad) poses in the base frame B [m].
struct TargetPair {
  std::array<control::Transform, control::kNumArms> X_BT;  ///< index control::arm_index(arm)
};

/// Reads a target file: `left:` and `right:`, each a pose (see above) of the tool in B [m].
/// @throws ConfigLoadError naming `path`.
[[nodiscard]] TargetPair load_target_file(const std::string& path);

/// As load_target_file() on the text of a file; `file_name_for_errors` only labels the errors.
/// @throws ConfigLoadError
[[nodiscard]] TargetPair parse_target_yaml(const std::string& text, const std::string& file_name_for_errors);

}  // namespace dualarm::config
