// Robot-model files (config/robot_config.hpp, parse_robot_yaml): the input is the text of a file.
// Start-up code that throws by design, so a rejection is fine; what is checked:
//  - a rejection is a std::exception whose message starts with the file name (the header's
//    contract: every rejection names the file), and a ConfigLoadError gives file() back;
//  - an accepted file passes control::validate(), has unit joint axes and orthonormal rotations,
//    and survives robot_to_yaml -> parse_robot_yaml to the documented tolerances (lengths and
//    limits to a few ulp, rotation entries to 1e-14).
// Crashes, sanitizer reports and exceptions of other types are bugs (they escape the target).
#include "fuzz_target.hpp"

#include <dualarm/config/robot_config.hpp>
#include <dualarm/control/robot_model.hpp>

#include <cmath>
#include <exception>
#include <limits>
#include <string>

namespace {

using dualarm::config::ConfigLoadError;
using dualarm::control::RobotModelParams;
using dualarm::control::Transform;

constexpr const char* kFile = "fuzz_robot.yaml";

bool close(double a, double b) {
  return std::abs(a - b) <= 4.0 * std::numeric_limits<double>::epsilon() * std::abs(a) + 1e-300;
}

bool close(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return close(a.x(), b.x()) && close(a.y(), b.y()) && close(a.z(), b.z());
}

bool rotation_ok(const Eigen::Matrix3d& R) {
  return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-9 &&
         R.determinant() > 0.0;
}

bool same_pose(const Transform& a, const Transform& b) {
  return close(a.p, b.p) && (a.R - b.R).cwiseAbs().maxCoeff() <= 1e-14;
}

void check_accepted(const RobotModelParams& p) {
  FUZZ_CHECK(!dualarm::control::validate(p).has_value());
  for (const auto& j : p.joints) {
    FUZZ_CHECK(j.h_B.allFinite() && j.p_B.allFinite());
    FUZZ_CHECK(std::abs(j.h_B.norm() - 1.0) <= 1e-6);
    FUZZ_CHECK(std::isfinite(j.lower_rad) && std::isfinite(j.upper_rad) && std::isfinite(j.velocity_max_rad_s));
  }
  for (std::size_t k = 0; k < 2; ++k) {
    FUZZ_CHECK(rotation_ok(p.X_BF0[k].R) && rotation_ok(p.X_FT[k].R) && rotation_ok(p.X_FC[k].R));
    FUZZ_CHECK(p.X_BF0[k].p.allFinite() && p.X_FT[k].p.allFinite() && p.X_FC[k].p.allFinite());
  }
  FUZZ_CHECK(p.q_home.allFinite());

  const std::string text = dualarm::config::robot_to_yaml(p);
  RobotModelParams back;
  try {
    back = dualarm::config::parse_robot_yaml(text, "round_trip.yaml");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot_to_yaml wrote a file parse_robot_yaml rejects: %s\n%s\n", e.what(), text.c_str());
    ::dualarm::fuzz::property_failed("the written file parses back", __FILE__, __LINE__);
  }
  FUZZ_CHECK(back.name == p.name);
  for (std::size_t i = 0; i < p.joints.size(); ++i) {
    const auto &a = p.joints[i], &b = back.joints[i];
    FUZZ_CHECK(a.name == b.name);
    FUZZ_CHECK(close(a.h_B, b.h_B) && close(a.p_B, b.p_B));
    FUZZ_CHECK(close(a.lower_rad, b.lower_rad) && close(a.upper_rad, b.upper_rad) &&
               close(a.velocity_max_rad_s, b.velocity_max_rad_s));
    FUZZ_CHECK(close(p.q_home[static_cast<Eigen::Index>(i)], back.q_home[static_cast<Eigen::Index>(i)]));
  }
  for (std::size_t k = 0; k < 2; ++k)
    FUZZ_CHECK(same_pose(p.X_BF0[k], back.X_BF0[k]) && same_pose(p.X_FT[k], back.X_FT[k]) &&
               same_pose(p.X_FC[k], back.X_FC[k]));
}

}  // namespace

DUALARM_FUZZ_TARGET(fuzz_robot_config) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RobotModelParams p;
  try {
    p = dualarm::config::parse_robot_yaml(text, kFile);
  } catch (const ConfigLoadError& e) {
    FUZZ_CHECK(e.file() == kFile);
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ": ", 0) == 0);
    return;
  } catch (const std::exception& e) {
    // Start-up code may throw, but every rejection names the file (robot_config.hpp's contract).
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ": ", 0) == 0);
    return;
  }
  check_accepted(p);
}
