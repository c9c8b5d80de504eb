// Strict JSON field reader and writer (see json_fields.hpp).
#include "common/json_fields.hpp"

#include <algorithm>
#include <charconv>
#include <functional>
#include <set>
#include <numbers>

namespace roverlab::input {
namespace {

// Longest dump of a found value shown in an error message [characters].
constexpr std::size_t kMaxValueDump = 60;
// Deepest nesting of arrays and objects shown in that dump; deeper ones print as [...] / {...}.
constexpr int kMaxValueDumpDepth = 8;

std::string unit_suffix(std::string_view unit) {
  return unit.empty() ? std::string() : " [" + std::string(unit) + "]";
}

}  // namespace

bool Range::contains(double value) const {
  if (!std::isfinite(value)) return false;
  const bool above = min_inclusive ? value >= min : value > min;
  const bool below = max_inclusive ? value <= max : value < max;
  return above && below;
}

std::string Range::describe(std::string_view unit) const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  std::string text = "a number";
  if (has_min && has_max) {
    text += std::string(" in ") + (min_inclusive ? "[" : "(") + format_number(min) + ", " +
            format_number(max) + (max_inclusive ? "]" : ")");
  } else if (has_min) {
    text += std::string(min_inclusive ? " >= " : " > ") + format_number(min);
  } else if (has_max) {
    text += std::string(max_inclusive ? " <= " : " < ") + format_number(max);
  }
  return text + unit_suffix(unit);
}

std::string format_number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

namespace {

// Appends the compact dump of `value` (nlohmann's dump() form) to `out`, stopping once `out`
// is longer than kMaxValueDump and printing containers below kMaxValueDumpDepth as [...] /
// {...}: the recursion is bounded by both, whatever the document's size or depth.
void append_bounded_dump(const Json& value, int depth, std::string& out) {
  if (out.size() > kMaxValueDump) return;
  const bool array = value.is_array();
  if (!array && !value.is_object()) {
    out += value.dump();  // a scalar: no recursion
    return;
  }
  if (depth >= kMaxValueDumpDepth && !value.empty()) {
    out += array ? "[...]" : "{...}";
    return;
  }
  out += array ? '[' : '{';
  bool first = true;
  for (auto it = value.begin(); it != value.end() && out.size() <= kMaxValueDump; ++it) {
    if (!first) out += ',';
    first = false;
    if (!array) out += Json(it.key()).dump() + ':';
    append_bounded_dump(*it, depth + 1, out);
  }
  out += array ? ']' : '}';
}

}  // namespace

std::string describe_value(const Json& value) {
  std::string dump;
  append_bounded_dump(value, 0, dump);
  if (dump.size() > kMaxValueDump) dump = dump.substr(0, kMaxValueDump) + "...";
  switch (value.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return "the boolean " + dump;
    case Json::value_t::string: return "the string " + dump;
    case Json::value_t::array: return "an array " + dump;
    case Json::value_t::object: return "an object " + dump;
    default: return dump;  // numbers: the value itself
  }
}

std::pair<int, int> line_and_column(std::string_view text, std::size_t offset) {
  int line = 1;
  int column = 1;
  for (std::size_t i = 0; i < std::min(offset, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

namespace {

// Tracks the JSON Pointer of the value being parsed so that a repeated key in one object, which
// nlohmann::json would silently resolve to the last value, can be reported.
class DuplicateKeyFinder {
 public:
  bool operator()(int, Json::parse_event_t event, Json& parsed) {
    using Event = Json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        frames_.push_back({event == Event::array_start, 0, {}, {}});
        break;
      case Event::key: {
        Frame& frame = frames_.back();
        frame.key = parsed.get<std::string>();
        if (!frame.keys.insert(frame.key).second) duplicates_.push_back(pointer());
        break;
      }
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        completed();
        break;
      case Event::value:
        completed();
        break;
    }
    return true;
  }
  [[nodiscard]] const std::vector<std::string>& duplicates() const { return duplicates_; }

 private:
  struct Frame {
    bool array;
    std::size_t index;
    std::set<std::string> keys;
    std::string key;
  };
  void completed() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }
  std::string pointer() const {
    std::string text;
    for (const Frame& frame : frames_) {
      text += "/" + (frame.array ? std::to_string(frame.index) : escape_pointer_token(frame.key));
    }
    return text;
  }
  std::vector<Frame> frames_;
  std::vector<std::string> duplicates_;
};


}  // namespace

// Byte offset of the first '[' or '{' (outside strings) that opens a level deeper than
// kMaxJsonNestingDepth, or npos. A linear scan: syntax errors are left to the parser.
std::size_t find_excess_nesting(std::string_view text) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character cannot end the string
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonNestingDepth) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return std::string_view::npos;
}

Json parse_json_text(std::string_view text, const std::string& file) {
  // A NUL byte ends the text for the JSON parser, which would accept what follows unread; and
  // the text is stored verbatim (the results file's input_json): refused wherever it stands.
  if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos) {
    const auto [line, column] = line_and_column(text, nul);
    ErrorSink sink(file);
    sink.add("", "a JSON text without NUL bytes",
             "a NUL byte at line " + std::to_string(line) + ", column " + std::to_string(column));
    sink.throw_if_any();
  }
  if (const std::size_t offset = find_excess_nesting(text); offset != std::string_view::npos) {
    const auto [line, column] = line_and_column(text, offset);
    ErrorSink sink(file);
    sink.add("", "arrays and objects nested at most " + std::to_string(kMaxJsonNestingDepth) +
                     " levels deep",
             "level " + std::to_string(kMaxJsonNestingDepth + 1) + " opened at line " +
                 std::to_string(line) + ", column " + std::to_string(column));
    sink.throw_if_any();
  }
  try {
    DuplicateKeyFinder finder;
    Json document = Json::parse(text, std::ref(finder));
    if (!finder.duplicates().empty()) {
      ErrorSink sink(file);
      for (const std::string& pointer : finder.duplicates()) {
        sink.add(pointer, "each key at most once in its object", "the key a second time");
      }
      sink.throw_if_any();
    }
    return document;
  } catch (const Json::parse_error& error) {
    // nlohmann reports the byte after the offending token; point at the last byte read.
    const std::size_t offset = error.byte > 0 ? error.byte - 1 : 0;
    const auto [line, column] = line_and_column(text, offset);
    std::string what = error.what();
    const auto colon = what.rfind(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    ErrorSink sink(file);
    sink.add("", "valid JSON (RFC 8259)",
             "a syntax error at line " + std::to_string(line) + ", column " +
                 std::to_string(column) + ": " + what);
    sink.throw_if_any();
  } catch (const Json::out_of_range& error) {
    // A number beyond the double range (1e999): nlohmann throws out_of_range.406 without a
    // position; the file is valid JSON syntax but not representable.
    std::string what = error.what();
    const auto colon = what.rfind(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    ErrorSink sink(file);
    sink.add("", "numbers within the range of a double (|x| < 1.8e308)", what);
    sink.throw_if_any();
  }
  return {};
}

FieldReader::FieldReader(const Json& object, std::string pointer, ErrorSink& sink)
    : object_(object.is_object() ? &object : nullptr), pointer_(std::move(pointer)), sink_(sink) {
  if (object_ == nullptr) sink_.add(pointer_, "an object", describe_value(object));
}

std::string FieldReader::pointer(std::string_view key) const {
  return pointer_ + "/" + escape_pointer_token(key);
}

bool FieldReader::has(std::string_view key) { return member(key) != nullptr; }

const Json* FieldReader::member(std::string_view key) {
  known_.emplace_back(key);
  if (object_ == nullptr) return nullptr;
  const auto it = object_->find(std::string(key));
  return it == object_->end() ? nullptr : &*it;
}

const Json* FieldReader::take(std::string_view key, bool required, std::string_view expected) {
  const Json* found = member(key);
  if (found == nullptr && required && object_ != nullptr) {
    sink_.add(pointer(key), std::string(expected), "nothing (the key is required)");
  }
  return found;
}

void FieldReader::number(std::string_view key, double& value, const Range& range,
                         std::string_view unit, bool required) {
  const std::string expected = range.describe(unit);
  const Json* member = take(key, required, expected);
  if (member == nullptr) return;
  if (!member->is_number()) {
    sink_.add(pointer(key), expected, describe_value(*member));
    return;
  }
  const double candidate = member->get<double>();
  if (!range.contains(candidate)) {
    sink_.add(pointer(key), expected, format_number(candidate));
    return;
  }
  value = candidate;
}

void FieldReader::angle_deg(std::string_view key, double& radians, const Range& range_deg,
                            bool required) {
  double degrees = radians * 180.0 / std::numbers::pi;
  const bool present = has(key);
  number(key, degrees, range_deg, "deg", required);
  if (present) radians = degrees * std::numbers::pi / 180.0;
}

void FieldReader::integer(std::string_view key, int& value, int min, int max, bool required) {
  const std::string expected =
      "a whole number in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  const Json* member = take(key, required, expected);
  if (member == nullptr) return;
  if (member->is_number_integer()) {
    const auto candidate = member->get<long long>();
    if (candidate >= min && candidate <= max) {
      value = static_cast<int>(candidate);
      return;
    }
  } else if (member->is_number_float()) {
    const double candidate = member->get<double>();
    if (candidate == std::floor(candidate) && candidate >= min && candidate <= max) {
      value = static_cast<int>(candidate);
      return;
    }
  }
  sink_.add(pointer(key), expected, describe_value(*member));
}

void FieldReader::boolean(std::string_view key, bool& value, bool required) {
  const Json* member = take(key, required, "true or false");
  if (member == nullptr) return;
  if (!member->is_boolean()) {
    sink_.add(pointer(key), "true or false", describe_value(*member));
    return;
  }
  value = member->get<bool>();
}

void FieldReader::text(std::string_view key, std::string& value, bool required) {
  const Json* member = take(key, required, "a string");
  if (member == nullptr) return;
  if (!member->is_string()) {
    sink_.add(pointer(key), "a string", describe_value(*member));
    return;
  }
  value = member->get<std::string>();
}

void FieldReader::number_list(std::string_view key, std::vector<double>& values,
                              const Range& range, std::string_view unit, bool allow_scalar,
                              bool required) {
  const Json* list = this->member(key);
  const std::string list_pointer = this->pointer(key);
  const std::string expected =
      std::string(allow_scalar ? "a number or a non-empty array of numbers, each "
                               : "a non-empty array of numbers, each ") +
      range.describe(unit);
  if (list == nullptr) {
    if (required) sink_.add(list_pointer, expected, "nothing (the key is required)");
    return;
  }
  if (allow_scalar && list->is_number()) {
    const double value = list->get<double>();
    if (range.contains(value)) {
      values = {value};
    } else {
      sink_.add(list_pointer, expected, format_number(value));
    }
    return;
  }
  if (!list->is_array() || list->empty()) {
    sink_.add(list_pointer, expected, describe_value(*list));
    return;
  }
  std::vector<double> parsed;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Json& item = (*list)[i];
    const std::string item_pointer = list_pointer + "/" + std::to_string(i);
    if (!item.is_number()) {
      sink_.add(item_pointer, range.describe(unit), describe_value(item));
      continue;
    }
    const double value = item.get<double>();
    if (!range.contains(value)) {
      sink_.add(item_pointer, range.describe(unit), format_number(value));
      continue;
    }
    parsed.push_back(value);
  }
  if (parsed.size() == list->size()) values = parsed;
}

void FieldReader::finish() {
  if (object_ == nullptr) return;
  std::vector<std::string> valid = known_;
  std::sort(valid.begin(), valid.end());
  valid.erase(std::unique(valid.begin(), valid.end()), valid.end());
  std::string valid_list;
  for (const std::string& key : valid) valid_list += (valid_list.empty() ? "" : ", ") + key;
  for (const auto& [key, member] : object_->items()) {
    if (!std::binary_search(valid.begin(), valid.end(), key)) {
      sink_.add(pointer(key), "one of the keys " + valid_list,
                "the unknown key \"" + key + "\"");
    }
  }
}

void FieldWriter::number(std::string_view key, const double& value, const Range&, std::string_view,
                         bool) {
  if (std::isnan(value)) return;
  if (std::isinf(value)) {
    return;  // "no limit": an absent key means the same when read back
  }
  object_[std::string(key)] = value;
}

void FieldWriter::angle_deg(std::string_view key, const double& radians, const Range&, bool) {
  if (std::isnan(radians)) return;
  object_[std::string(key)] = radians * 180.0 / std::numbers::pi;
}

void FieldWriter::integer(std::string_view key, const int& value, int, int, bool) {
  object_[std::string(key)] = value;
}

void FieldWriter::boolean(std::string_view key, const bool& value, bool) {
  object_[std::string(key)] = value;
}

void FieldWriter::text(std::string_view key, const std::string& value, bool) {
  object_[std::string(key)] = value;
}

}  // namespace roverlab::input
