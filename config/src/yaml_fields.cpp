// The shared YAML field reader (yaml_fields.hpp) and ConfigLoadError (load_error.hpp).
#include <dualarm/config/load_error.hpp>
#include <dualarm/config/yaml_fields.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

namespace dualarm::config {

namespace {

std::string join_what(const std::string& file, const std::string& field, const std::string& reason) {
  return field.empty() ? file + ": " + reason : file + ": " + field + ": " + reason;
}

}  // namespace

ConfigLoadError::ConfigLoadError(std::string file, std::string field, std::string reason)
    : std::runtime_error(join_what(file, field, reason)),
      file_(std::move(file)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

namespace yaml {

namespace {

std::string at_line(const YAML::Mark& mark) {
  return mark.is_null() ? std::string() : " (line " + std::to_string(mark.line + 1) + ")";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

bool parse_double(std::string_view s, double& out) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  static constexpr std::pair<std::string_view, double> kSpecial[] = {
      {".inf", inf},   {".Inf", inf},   {".INF", inf},   {"+.inf", inf}, {"+.Inf", inf}, {"+.INF", inf},
      {"-.inf", -inf}, {"-.Inf", -inf}, {"-.INF", -inf}, {".nan", nan},  {".NaN", nan},  {".NAN", nan}};
  for (const auto& [text, value] : kSpecial) {
    if (s == text) {
      out = value;
      return true;
    }
  }
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

std::string format_number(double v) {
  if (v == 0.0) v = 0.0;  // never write "-0"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

// (append, not operator+: GCC 12 -O3 warns -Wrestrict on "[" + std::string, a false positive.)
std::string format_vector(const control::Vector3d& v) {
  std::string s = "[";
  s.append(format_number(v.x())).append(", ").append(format_number(v.y())).append(", ");
  s.append(format_number(v.z())).append("]");
  return s;
}

std::string format_vector2(const Eigen::Vector2d& v) {
  std::string s = "[";
  s.append(format_number(v.x())).append(", ").append(format_number(v.y())).append("]");
  return s;
}

std::string child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string element(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (empty value)";
    case YAML::NodeType::Scalar:
      return (node.Tag() == "!" ? "the quoted string \"" : "'") + node.Scalar() + (node.Tag() == "!" ? "\"" : "'");
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw ConfigLoadError(path, "", "cannot open file (no such file)");
  if (std::filesystem::is_directory(status)) throw ConfigLoadError(path, "", "cannot open file (it is a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigLoadError(path, "", "cannot open file (permission denied or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigLoadError(path, "", "cannot read file");
  return text.str();
}

Parser::Parser(std::string file, std::string base_dir) : file_(std::move(file)), base_dir_(std::move(base_dir)) {}

void Parser::fail(const std::string& field, const std::string& reason, const YAML::Mark& mark) const {
  throw ConfigLoadError(file_, field, reason + at_line(mark));
}

YAML::Node Parser::load(const std::string& text) const {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigLoadError(file_, "",
                          "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                              std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

void Parser::expect_map(const YAML::Node& node, const std::string& path, Keys allowed) const {
  std::string expected;
  for (auto k : allowed) expected += (expected.empty() ? "" : ", ") + std::string(k);
  if (!node.IsMap()) {
    if (path.empty()) throw ConfigLoadError(file_, "", "the top level must be a mapping with keys " + expected);
    fail(path, "expected a mapping with keys " + expected + ", got " + describe(node), node.Mark());
  }
  std::vector<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) fail(path, "keys must be plain names", kv.first.Mark());
    const std::string key = kv.first.Scalar();
    const std::string field = child(path, key);
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) fail(field, "duplicate key", kv.first.Mark());
    seen.push_back(key);
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string hint;
    std::size_t best = 4;  // suggest only close matches
    for (auto k : allowed) {
      if (const std::size_t d = edit_distance(key, k); d < best) {
        best = d;
        hint = "; did you mean '" + std::string(k) + "'?";
      }
    }
    fail(field, "unknown key (expected one of: " + expected + ")" + hint, kv.first.Mark());
  }
}

void Parser::expect_optional_map(const YAML::Node& node, const std::string& path, Keys allowed) const {
  if (present(node)) expect_map(node, path, allowed);
}

YAML::Node Parser::require(const YAML::Node& map, const std::string& path, std::string_view key) const {
  const YAML::Node value = map[std::string(key)];
  if (!value.IsDefined()) {
    const YAML::Mark mark = map.Mark();
    throw ConfigLoadError(
        file_, child(path, key),
        mark.is_null() ? std::string("missing field")
                       : "missing field (in the mapping that starts at line " + std::to_string(mark.line + 1) + ")");
  }
  return value;
}

double Parser::number(const YAML::Node& node, const std::string& field) const {
  marks_[field] = node.Mark();
  double value = 0.0;
  if (!node.IsScalar() || node.Tag() == "!" || !parse_double(node.Scalar(), value))
    fail(field, "expected a number, got " + describe(node), node.Mark());
  if (!std::isfinite(value)) fail(field, "must be a finite number, got " + node.Scalar(), node.Mark());
  return value;
}

control::Vector3d Parser::vector3(const YAML::Node& node, const std::string& field) const {
  const auto v = numbers<3>(node, field);
  return {v[0], v[1], v[2]};
}

Eigen::Vector2d Parser::vector2(const YAML::Node& node, const std::string& field) const {
  const auto v = numbers<2>(node, field);
  return {v[0], v[1]};
}

int Parser::whole_number(const YAML::Node& node, const std::string& field) const {
  const double v = number(node, field);
  if (v != std::floor(v) || std::abs(v) > 1e9) fail(field, "expected an integer", node.Mark());
  return static_cast<int>(v);
}

std::string Parser::text(const YAML::Node& node, const std::string& field) const {
  if (!node.IsScalar()) fail(field, "expected a string, got " + describe(node), node.Mark());
  return node.Scalar();
}

YAML::Mark Parser::mark_of(const std::string& field) const {
  const auto it = marks_.find(field);
  return it == marks_.end() ? YAML::Mark::null_mark() : it->second;
}

bool Parser::present(const YAML::Node& node) { return node && !node.IsNull(); }

std::string Parser::scalar(const YAML::Node& node, const std::string& field) const {
  if (!node.IsScalar()) fail(field, "expected a scalar");
  return node.Scalar();
}

std::string Parser::text_setting(const YAML::Node& node, const std::string& field, bool required,
                                 const std::string& def) const {
  if (!present(node)) {
    if (required) fail(field, "required");
    return def;
  }
  const std::string s = scalar(node, field);
  if (s.empty()) fail(field, "must not be empty");
  return s;
}

std::string Parser::path_setting(const YAML::Node& node, const std::string& field, bool required) const {
  const std::string s = text_setting(node, field, required);
  if (s.empty() || base_dir_.empty()) return s;
  const std::filesystem::path p(s);
  return p.is_absolute() ? s : (std::filesystem::path(base_dir_) / p).lexically_normal().string();
}

long long Parser::integer_setting(const YAML::Node& node, const std::string& field, long long lo, long long hi,
                                  long long def) const {
  if (!present(node)) return def;
  const std::string s = scalar(node, field);
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(s, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) fail(field, "'" + s + "' is not an integer");
  if (v < lo || v > hi)
    fail(field, std::to_string(v) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

double Parser::number_setting(const YAML::Node& node, const std::string& field, double def, bool positive) const {
  if (!present(node)) return def;
  const std::string s = scalar(node, field);
  double v = 0.0;
  std::size_t used = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size() || !std::isfinite(v)) fail(field, "'" + s + "' is not a finite number");
  if (positive && !(v > 0.0)) fail(field, "must be > 0");
  return v;
}

bool Parser::bool_setting(const YAML::Node& node, const std::string& field, bool def) const {
  if (!present(node)) return def;
  const std::string s = scalar(node, field);
  if (s == "true" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "no" || s == "off") return false;
  fail(field, "'" + s + "' is not true or false");
}

control::Vector3d Parser::vector3_setting(const YAML::Node& node, const std::string& field,
                                          const control::Vector3d& def) const {
  if (!present(node)) return def;
  if (!node.IsSequence() || node.size() != 3) fail(field, "expected three numbers [x, y, z]");
  control::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) v[static_cast<Eigen::Index>(i)] = number_setting(node[i], element(field, i), 0.0);
  return v;
}

}  // namespace yaml
}  // namespace dualarm::config
