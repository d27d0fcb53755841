#include "options.hpp"

#include <dualarm/config/robot_config.hpp>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace dualarm::tools {

control::RobotModelParams load_robot(const std::string& path) {
  if (path.empty()) return control::sda10_params();
  return config::load_robot_file(path);
}

std::vector<double> parse_csv_numbers(const std::string& text, std::size_t expected, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(v))
      throw std::invalid_argument(what + ": '" + item + "' is not a finite number");
    out.push_back(v);
  }
  if (out.size() != expected)
    throw std::invalid_argument(what + ": expected " + std::to_string(expected) + " comma-separated values, got " +
                                std::to_string(out.size()));
  return out;
}

}  // namespace dualarm::tools
