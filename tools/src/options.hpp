#pragma once
// Helpers shared by the subcommands: loading the robot model from the built-in default or a file,
// parsing comma-separated vectors.

#include <dualarm/control/robot_model.hpp>

#include <string>
#include <vector>

namespace dualarm::tools {

/// The built-in SDA10 when `path` is empty, else the YAML file (throws config::ConfigLoadError).
control::RobotModelParams load_robot(const std::string& path);

/// "a,b,c" -> numbers; throws std::invalid_argument naming `what` on a bad entry or count.
std::vector<double> parse_csv_numbers(const std::string& text, std::size_t expected, const std::string& what);

}  // namespace dualarm::tools
