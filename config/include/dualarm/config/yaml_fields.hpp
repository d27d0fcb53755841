#pragma once
/// @file The one YAML field reader of every dualarm file format: robot models and targets, object
/// data sheets, tag layouts, operator scripts and the run configuration. Every error is a
/// ConfigLoadError "<file>: <field>: <reason> (line N)": the field is the YAML path the user edits
/// (a dotted path with [i] for list elements, empty for whole-file problems), the line (1-based)
/// is given where the file has one.
///
/// Two families of readers:
///  - strict readers (number, numbers, vector3, integer, text, ...): the value must be there
///    (require() it first) and be exactly what is asked: quoted numbers, non-finite numbers and
///    wrong sizes are errors;
///  - settings (*_setting): an absent or null value gives the default; scalars are read as
///    strtod / strtoll (base 0, so 0x20) read them. Used by the run configuration.
///
/// Also the file reader (read_file) and the number format of every file writer (format_number).
///
/// Start-up only: everything here allocates and throws; never on the cycle.

#include <dualarm/config/load_error.hpp>
#include <dualarm/control/types.hpp>

#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <cstddef>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <system_error>

namespace dualarm::config::yaml {

/// Parses a YAML plain scalar as a double: decimal/exponent notation (optional leading '+') and
/// YAML's .inf/-.inf/.nan spellings. @return false if any character is left over.
[[nodiscard]] bool parse_double(std::string_view s, double& out);

/// Parses a decimal integer (no sign for unsigned types). @return false if any character is
/// left over or the value does not fit `Int`.
template <typename Int>
[[nodiscard]] bool parse_int(std::string_view s, Int& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

/// "path.key" ("key" at the top level).
[[nodiscard]] std::string child(const std::string& path, std::string_view key);
/// "path[i]".
[[nodiscard]] std::string element(const std::string& path, std::size_t i);
/// What a node holds, for "got ..." in errors: "'abc'", "the quoted string \"abc\"", "a sequence".
[[nodiscard]] std::string describe(const YAML::Node& node);

using Keys = std::initializer_list<std::string_view>;

/// `v` in the shortest form that parses back to the identical double (0 for -0), as every
/// dualarm file writer writes numbers.
[[nodiscard]] std::string format_number(double v);
/// "[x, y, z]" of format_number()s.
[[nodiscard]] std::string format_vector(const control::Vector3d& v);
/// "[x, y]" of format_number()s.
[[nodiscard]] std::string format_vector2(const Eigen::Vector2d& v);

/// The text of the file at `path`. @throws ConfigLoadError(path, "", "cannot open file (no such
/// file)" | "cannot open file (it is a directory)" | "cannot open file (permission denied or
/// unreadable)" | "cannot read file").
[[nodiscard]] std::string read_file(const std::string& path);

/// Reads the fields of one file; every failure names the file given at construction.
class Parser {
 public:
  /// `file` labels the errors; relative paths read by path_setting() are resolved against
  /// `base_dir` (none when empty).
  explicit Parser(std::string file, std::string base_dir = {});

  /// @throws ConfigLoadError(file, field, reason + " (line N)" when `mark` has a line).
  [[noreturn]] void fail(const std::string& field, const std::string& reason,
                         const YAML::Mark& mark = YAML::Mark::null_mark()) const;

  /// The document in `text`. @throws ConfigLoadError "YAML syntax error at line N, column M: ...".
  [[nodiscard]] YAML::Node load(const std::string& text) const;

  /// `node` must be a mapping whose keys are all in `allowed`, each once (an unknown key near a
  /// known one gets "did you mean").
  void expect_map(const YAML::Node& node, const std::string& path, Keys allowed) const;
  /// As expect_map(), but an absent or null node (an optional section) passes.
  void expect_optional_map(const YAML::Node& node, const std::string& path, Keys allowed) const;

  /// map[key], which must be there: "missing field" otherwise.
  [[nodiscard]] YAML::Node require(const YAML::Node& map, const std::string& path, std::string_view key) const;

  // ---- strict readers ----

  /// A finite number, not quoted. Remembers where `field` is (mark_of()).
  [[nodiscard]] double number(const YAML::Node& node, const std::string& field) const;

  /// A sequence of exactly N numbers (fields field[0] ... field[N-1]).
  template <std::size_t N>
  [[nodiscard]] std::array<double, N> numbers(const YAML::Node& node, const std::string& field) const {
    marks_[field] = node.Mark();
    if (!node.IsSequence())
      fail(field, "expected a sequence of " + std::to_string(N) + " numbers, got " + describe(node), node.Mark());
    if (node.size() != N)
      fail(field, "expected " + std::to_string(N) + " numbers, got " + std::to_string(node.size()), node.Mark());
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number(node[i], element(field, i));
    marks_[field] = node.Mark();
    return out;
  }

  /// [x, y, z].
  [[nodiscard]] control::Vector3d vector3(const YAML::Node& node, const std::string& field) const;
  /// [x, y].
  [[nodiscard]] Eigen::Vector2d vector2(const YAML::Node& node, const std::string& field) const;

  /// A decimal integer that fits `Int` (no sign for unsigned types), not quoted.
  template <typename Int>
  [[nodiscard]] Int integer(const YAML::Node& node, const std::string& field) const {
    Int value{};
    if (!node.IsScalar() || node.Tag() == "!" || !parse_int(node.Scalar(), value))
      fail(field, "expected a non-negative integer in range", node.Mark());
    return value;
  }

  /// A number with no fractional part, |v| <= 1e9 (e.g. a tag id written as 3 or 3.0).
  [[nodiscard]] int whole_number(const YAML::Node& node, const std::string& field) const;

  /// A scalar, as written.
  [[nodiscard]] std::string text(const YAML::Node& node, const std::string& field) const;

  /// Where `field` was read by number() / numbers() (null when it was not).
  [[nodiscard]] YAML::Mark mark_of(const std::string& field) const;

  // ---- settings: absent or null gives the default ----

  /// Neither absent nor null.
  [[nodiscard]] static bool present(const YAML::Node& node);
  /// A scalar, as written: "expected a scalar" otherwise.
  [[nodiscard]] std::string scalar(const YAML::Node& node, const std::string& field) const;
  /// A non-empty scalar; absent: "required" if `required`, else `def`.
  [[nodiscard]] std::string text_setting(const YAML::Node& node, const std::string& field, bool required,
                                         const std::string& def = "") const;
  /// text_setting(), a relative path resolved against the base directory.
  [[nodiscard]] std::string path_setting(const YAML::Node& node, const std::string& field, bool required) const;
  /// An integer (strtoll, base 0: 0x20 is 32) in [lo, hi]; absent: `def`.
  [[nodiscard]] long long integer_setting(const YAML::Node& node, const std::string& field, long long lo, long long hi,
                                          long long def) const;
  /// A finite number (strtod), > 0 if `positive`; absent: `def`.
  [[nodiscard]] double number_setting(const YAML::Node& node, const std::string& field, double def,
                                      bool positive = false) const;
  /// true/yes/on or false/no/off; absent: `def`.
  [[nodiscard]] bool bool_setting(const YAML::Node& node, const std::string& field, bool def) const;
  /// [x, y, z] of number_setting()s; absent: `def`.
  [[nodiscard]] control::Vector3d vector3_setting(const YAML::Node& node, const std::string& field,
                                                  const control::Vector3d& def) const;

  [[nodiscard]] const std::string& file() const noexcept { return file_; }

 private:
  std::string file_;
  std::string base_dir_;
  mutable std::map<std::string, YAML::Mark> marks_;  // YAML path -> where it is in the file
};

}  // namespace dualarm::config::yaml
