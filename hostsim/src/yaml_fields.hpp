#pragma once
// Private to hostsim: the YAML field reader of the object files and the operator scripts. Every
// error names the file, the field (a dotted path with [i] for list elements) and the line.
// Start-up only (allocates, throws std::runtime_error).

#include <dualarm/control/types.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace dualarm::hostsim::detail {

using Vector3d = control::Vector3d;

inline bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

template <typename Int>
inline bool parse_int(std::string_view s, Int& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

inline std::string child(const std::string& path, std::string_view key) {
  std::string s = path;
  if (!s.empty()) s.append(".");
  s.append(key);
  return s;
}

inline std::string element(const std::string& path, std::size_t i) {
  std::string s = path;
  s.append("[").append(std::to_string(i)).append("]");
  return s;
}

using Keys = std::initializer_list<std::string_view>;

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& reason,
                         const YAML::Mark& mark = YAML::Mark::null_mark()) const {
    std::string what = file_;
    what.append(": ");
    if (!field.empty()) what.append(field).append(": ");
    what.append(reason);
    if (!mark.is_null()) what.append(" (line ").append(std::to_string(mark.line + 1)).append(")");
    throw std::runtime_error(what);
  }

  YAML::Node load(const std::string& text) const {
    try {
      return YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      fail("", "YAML syntax error: " + e.msg, e.mark);
    }
  }

  void expect_map(const YAML::Node& node, const std::string& path, Keys allowed) const {
    if (!node.IsMap()) fail(path, "expected a mapping", node.Mark());
    std::vector<std::string> seen;
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) fail(path, "keys must be plain names", kv.first.Mark());
      const std::string key = kv.first.Scalar();
      if (std::find(seen.begin(), seen.end(), key) != seen.end())
        fail(child(path, key), "duplicate key", kv.first.Mark());
      seen.push_back(key);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        fail(child(path, key), "unknown key", kv.first.Mark());
    }
  }

  YAML::Node require(const YAML::Node& map, const std::string& path, std::string_view key) const {
    const YAML::Node value = map[std::string(key)];
    if (!value.IsDefined()) fail(child(path, key), "missing field", map.Mark());
    return value;
  }

  double number(const YAML::Node& node, const std::string& field) const {
    double value = 0.0;
    if (!node.IsScalar() || node.Tag() == "!" || !parse_double(node.Scalar(), value))
      fail(field, "expected a number", node.Mark());
    if (!std::isfinite(value)) fail(field, "must be a finite number", node.Mark());
    return value;
  }

  template <typename Int>
  Int integer(const YAML::Node& node, const std::string& field) const {
    Int value{};
    if (!node.IsScalar() || node.Tag() == "!" || !parse_int(node.Scalar(), value))
      fail(field, "expected a non-negative integer in range", node.Mark());
    return value;
  }

  Vector3d vector3(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() != 3) fail(field, "expected 3 numbers", node.Mark());
    return {number(node[0], element(field, 0)), number(node[1], element(field, 1)),
            number(node[2], element(field, 2))};
  }

  std::string text(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail(field, "expected a string", node.Mark());
    return node.Scalar();
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace dualarm::hostsim::detail

