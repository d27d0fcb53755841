#pragma once
/// @file The error of every rejected configuration file (robot models, targets, objects, tag
/// layouts, operator scripts, the run configuration).

#include <stdexcept>
#include <string>

namespace dualarm::config {

/// A rejected file. what() = "<file>: <field>: <reason>", e.g.
/// "robot.yaml: joints[3].axis: not a unit vector (|h| = 0.5)". `field` is the YAML path
/// (`a.b[2].c`); it is empty for whole-file problems (cannot read it, YAML syntax error, top level
/// not a mapping), and then what() = "<file>: <reason>". Reasons carry the line (1-based) where
/// the file has one.
class ConfigLoadError : public std::runtime_error {
 public:
  ConfigLoadError(std::string file, std::string field, std::string reason);

  const std::string& file() const noexcept { return file_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_;
  std::string field_;
  std::string reason_;
};

}  // namespace dualarm::config
