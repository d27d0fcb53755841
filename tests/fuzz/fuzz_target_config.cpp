// Target files (config/robot_config.hpp, parse_target_yaml): the input is the text of a file.
//  - a rejection is a std::exception whose message starts with the file name;
//  - an accepted target has finite positions and orthonormal, right-handed rotations (from
//    rpy_deg, or from a quaternion that was unit within 1e-6 and then normalised).
#include "fuzz_target.hpp"

#include <dualarm/config/robot_config.hpp>

#include <cmath>
#include <exception>
#include <string>

namespace {
constexpr const char* kFile = "fuzz_target.yaml";
}  // namespace

DUALARM_FUZZ_TARGET(fuzz_target_config) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dualarm::config::TargetPair t;
  try {
    t = dualarm::config::parse_target_yaml(text, kFile);
  } catch (const dualarm::config::ConfigLoadError& e) {
    FUZZ_CHECK(e.file() == kFile);
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ": ", 0) == 0);
    return;
  } catch (const std::exception& e) {
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ": ", 0) == 0);
    return;
  }
  for (const auto& X : t.X_BT) {
    FUZZ_CHECK(X.p.allFinite() && X.R.allFinite());
    FUZZ_CHECK((X.R.transpose() * X.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-9);
    FUZZ_CHECK(X.R.determinant() > 0.0);
  }
}
