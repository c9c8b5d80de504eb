// Strict field-by-field JSON reading and writing (the Drake yaml-archive idea): one field list
// per input struct, written once as a template over an "archive", serves the reader (which
// checks type, range and unit, collects every error with its JSON Pointer and rejects unknown
// keys, listing the valid ones) and the writer of the fully resolved spec.
#pragma once

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"

namespace roverlab::input {

using Json = nlohmann::json;

/// An allowed interval of a number, with its description for error messages.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), false, true}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static Range open(double lo, double hi) { return {lo, hi, false, false}; }
  static Range half_open(double lo, double hi) { return {lo, hi, true, false}; }

  [[nodiscard]] bool contains(double value) const;
  /// "a number > 0 [m]", "a number in [-1, 1] [-]", ...
  [[nodiscard]] std::string describe(std::string_view unit) const;
};

/// Short description of a JSON value for "found ..." (type and a truncated dump).
[[nodiscard]] std::string describe_value(const Json& value);
/// Renders a number the way error messages show it (shortest round-trip form).
[[nodiscard]] std::string format_number(double value);
/// Line and column (1-based) of a byte offset in a text.
[[nodiscard]] std::pair<int, int> line_and_column(std::string_view text, std::size_t offset);
/// Deepest nesting of arrays and objects accepted in an input file [levels]. The deepest
/// shipped input nests 8 levels; nlohmann::json parses iteratively but dumps, copies and
/// compares recursively, so a document of 60 000 nested arrays would overflow the stack in the
/// first error message or resolved dump. 100 leaves ample room for real inputs.
inline constexpr int kMaxJsonNestingDepth = 100;

/// Byte offset of the first '[' or '{' (outside strings) that opens a level deeper than
/// kMaxJsonNestingDepth, or npos; a linear scan that leaves syntax errors to the parser.
[[nodiscard]] std::size_t find_excess_nesting(std::string_view text);

/// Parses JSON text; a syntax error or a NUL byte becomes an InputError with line and column,
/// and so does nesting deeper than kMaxJsonNestingDepth (checked before parsing, at the first
/// bracket beyond the limit).
[[nodiscard]] Json parse_json_text(std::string_view text, const std::string& file);

/// Reads the members of one JSON object into struct fields. Absent optional members keep the
/// field's current value (its default). Call finish() last to report unknown keys.
class FieldReader {
 public:
  /// `object` must outlive the reader; a non-object is reported once and reads nothing.
  FieldReader(const Json& object, std::string pointer, ErrorSink& sink);

  [[nodiscard]] bool is_object() const { return object_ != nullptr; }
  [[nodiscard]] std::string pointer(std::string_view key) const;
  [[nodiscard]] const std::string& pointer() const { return pointer_; }
  [[nodiscard]] ErrorSink& sink() { return sink_; }

  /// Whether the member is present (marks it as a known key).
  bool has(std::string_view key);
  /// The member, or nullptr if absent (marks it as a known key).
  const Json* member(std::string_view key);

  /// A number in `range` with unit `unit` ("-" for dimensionless).
  void number(std::string_view key, double& value, const Range& range, std::string_view unit,
              bool required = false);
  /// A number given in degrees (the key ends in _deg), stored in radians; range in degrees.
  void angle_deg(std::string_view key, double& radians, const Range& range_deg,
                 bool required = false);
  /// A non-empty array of numbers each in `range` (or, with allow_scalar, a single number):
  /// every bad element is reported with its own pointer; `values` changes only if all are good.
  void number_list(std::string_view key, std::vector<double>& values, const Range& range,
                   std::string_view unit, bool allow_scalar, bool required);
  /// A whole number in [min, max].
  void integer(std::string_view key, int& value, int min, int max, bool required = false);
  void boolean(std::string_view key, bool& value, bool required = false);
  void text(std::string_view key, std::string& value, bool required = false);
  /// One of a fixed set of strings.
  template <class E>
  void choice(std::string_view key, E& value,
              std::initializer_list<std::pair<std::string_view, E>> options,
              bool required = false);
  /// Reports unknown keys (each with the list of valid keys).
  void finish();

 private:
  const Json* take(std::string_view key, bool required, std::string_view expected);

  const Json* object_;
  std::string pointer_;
  ErrorSink& sink_;
  std::vector<std::string> known_;
};

/// Writes struct fields into a JSON object, in SI (angles back to degrees for *_deg keys).
/// NaN (unset optional) fields are left out.
class FieldWriter {
 public:
  explicit FieldWriter(Json& object) : object_(object) {}
  void number(std::string_view key, const double& value, const Range&, std::string_view,
              bool = false);
  void angle_deg(std::string_view key, const double& radians, const Range&, bool = false);
  void integer(std::string_view key, const int& value, int, int, bool = false);
  void boolean(std::string_view key, const bool& value, bool = false);
  void text(std::string_view key, const std::string& value, bool = false);
  template <class E>
  void choice(std::string_view key, const E& value,
              std::initializer_list<std::pair<std::string_view, E>> options, bool = false) {
    for (const auto& [name, option] : options) {
      if (option == value) object_[std::string(key)] = std::string(name);
    }
  }

 private:
  Json& object_;
};

template <class E>
void FieldReader::choice(std::string_view key, E& value,
                         std::initializer_list<std::pair<std::string_view, E>> options,
                         bool required) {
  std::string expected = "one of";
  for (const auto& option : options) expected += " \"" + std::string(option.first) + "\"";
  const Json* member = take(key, required, expected);
  if (member == nullptr) return;
  if (member->is_string()) {
    const auto& name = member->get_ref<const std::string&>();
    for (const auto& [option_name, option] : options) {
      if (name == option_name) {
        value = option;
        return;
      }
    }
  }
  sink_.add(pointer(key), expected, describe_value(*member));
}

}  // namespace roverlab::input
