// Measured-data CSV reader (see measured_data.hpp; format in docs/file-formats.md "Measured data").
// Two passes: split the text into records and fields (RFC 4180 quoting, LF/CRLF, physical line
// numbers kept per field), then map the header to known columns and check every cell,
// collecting all errors in one ErrorSink.
#include "diagnose/measured_data.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>
#include <utility>

namespace roverlab::diagnose {
namespace {

using input::ErrorSink;

// Slip ratio bounds [-]: full braking (-1) to full spin (1); beyond them the ratio has no
// physical meaning (docs/model.md, slip definition).
constexpr double kSlipMin = -1.0;
constexpr double kSlipMax = 1.0;
// Slip angle bound [deg], inclusive: +-90 deg (pure side slip) is a valid measurement, e.g. the
// CMU trials; the model cannot predict it (tan beta), which the model side reports.
constexpr double kSlipAngleLimit_deg = 90.0;
// Largest whole number a pass or trial cell may hold (they are stored as int).
constexpr double kMaxWholeNumber = static_cast<double>(std::numeric_limits<int>::max());
// Longest cell text shown in the "found" part of an error [characters].
constexpr std::size_t kMaxCellDump = 60;

// --- columns --------------------------------------------------------------------------------

enum class Column {
  slip,
  vertical_load_N,
  drawbar_pull_N,
  torque_Nm,
  sinkage_m,
  lateral_force_N,
  slip_angle_deg,
  pass,
  trial,
  velocity_m_s,
  wheel,
};

// One known column: its name and what its cells must hold ("" = any text). The expected texts
// spell out the bounds above; the unit is in the column name.
struct ColumnSpec {
  std::string_view name;
  Column column;
  std::string_view expected;
};

constexpr std::array<ColumnSpec, 11> kColumns = {{
    {"slip", Column::slip, "a number in [-1, 1]"},
    {"vertical_load_N", Column::vertical_load_N, "a number > 0"},
    {"drawbar_pull_N", Column::drawbar_pull_N, "a number"},
    {"torque_Nm", Column::torque_Nm, "a number"},
    {"sinkage_m", Column::sinkage_m, "a number"},
    {"lateral_force_N", Column::lateral_force_N, "a number"},
    {"slip_angle_deg", Column::slip_angle_deg, "a number in [-90, 90]"},
    {"pass", Column::pass, "a whole number >= 1"},
    {"trial", Column::trial, "a whole number"},
    {"velocity_m_s", Column::velocity_m_s, "a number >= 0"},
    {"wheel", Column::wheel, ""},
}};

constexpr std::size_t kColumnCount = kColumns.size();

// kColumns is indexed by Column.
constexpr bool columns_in_enum_order() {
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (static_cast<std::size_t>(kColumns[i].column) != i) return false;
  }
  return true;
}
static_assert(columns_in_enum_order());

const ColumnSpec& spec(Column column) { return kColumns[static_cast<std::size_t>(column)]; }

std::optional<Column> find_column(std::string_view name) {
  for (const ColumnSpec& candidate : kColumns) {
    if (candidate.name == name) return candidate.column;
  }
  return std::nullopt;
}

std::optional<Channel> channel_of(Column column) {
  switch (column) {
    case Column::drawbar_pull_N: return Channel::drawbar_pull_N;
    case Column::torque_Nm: return Channel::torque_Nm;
    case Column::sinkage_m: return Channel::sinkage_m;
    case Column::lateral_force_N: return Channel::lateral_force_N;
    default: return std::nullopt;
  }
}

std::string valid_column_list() {
  std::string list;
  for (const ColumnSpec& column : kColumns) {
    list += (list.empty() ? "" : ", ") + std::string(column.name);
  }
  return list;
}

std::string channel_column_list() {
  std::string list;
  for (const Channel channel : kAllChannels) {
    list += (list.empty() ? "" : ", ") + std::string(to_string(channel));
  }
  return list;
}

// --- splitting the text into records and fields ----------------------------------------------

// One field of a record. A malformed quoted field keeps its problem for the second pass, where
// the column name is known.
struct Field {
  std::string text;
  int line = 0;  // physical line where the field starts
  bool quoted = false;
  std::string syntax_expected;  // non-empty if the field is malformed
  std::string syntax_found;
};

struct Record {
  int line = 0;  // physical line where the record starts
  std::vector<Field> fields;

  // An empty or whitespace-only line.
  [[nodiscard]] bool blank() const {
    return fields.size() == 1 && !fields[0].quoted && fields[0].text.empty() &&
           fields[0].syntax_expected.empty();
  }
};

bool is_blank_char(char c) { return c == ' ' || c == '\t'; }
bool is_line_end(char c) { return c == '\n' || c == '\r'; }

// Renders cell text for "found ...": quoted, control characters escaped, long text cut.
std::string quote_cell(std::string_view text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size() && i < kMaxCellDump; ++i) {
    if (text[i] == '\n') {
      out += "\\n";
    } else if (text[i] == '\r') {
      out += "\\r";
    } else if (text[i] == '\t') {
      out += "\\t";
    } else {
      out += text[i];
    }
  }
  if (text.size() > kMaxCellDump) out += "...";
  return out + "\"";
}

// Splits CSV text (RFC 4180) into records. Fields are trimmed of spaces and tabs outside
// quotes; a line ends at LF, CRLF or a lone CR.
class CsvSplitter {
 public:
  explicit CsvSplitter(std::string_view text) : text_(text) {}

  std::vector<Record> split() {
    std::vector<Record> records;
    while (pos_ < text_.size()) {
      Record record;
      record.line = line_;
      while (true) {
        record.fields.push_back(next_field());
        if (pos_ < text_.size() && text_[pos_] == ',') {
          ++pos_;
          continue;
        }
        skip_line_end();
        break;
      }
      records.push_back(std::move(record));
    }
    return records;
  }

 private:
  void skip_blanks() {
    while (pos_ < text_.size() && is_blank_char(text_[pos_])) ++pos_;
  }

  void skip_line_end() {
    if (pos_ >= text_.size()) return;
    if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
    ++pos_;
    ++line_;
  }

  Field next_field() {
    Field field;
    field.line = line_;
    skip_blanks();
    if (pos_ < text_.size() && text_[pos_] == '"') {
      read_quoted(field);
    } else {
      read_unquoted(field);
    }
    return field;
  }

  void read_unquoted(Field& field) {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != ',' && !is_line_end(text_[pos_])) ++pos_;
    std::size_t end = pos_;
    while (end > start && is_blank_char(text_[end - 1])) --end;
    field.text = std::string(text_.substr(start, end - start));
  }

  void read_quoted(Field& field) {
    field.quoted = true;
    ++pos_;  // opening quote
    // Content up to the closing quote; "" is one quote; line breaks are kept.
    while (true) {
      if (pos_ >= text_.size()) {
        field.syntax_expected = "a closing quote (\") for the quoted field";
        field.syntax_found = "the end of the file";
        return;
      }
      const char c = text_[pos_];
      if (c == '"') {
        if (pos_ + 1 < text_.size() && text_[pos_ + 1] == '"') {
          field.text += '"';
          pos_ += 2;
          continue;
        }
        ++pos_;
        break;
      }
      if (c == '\n') ++line_;
      if (c == '\r' && !(pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n')) ++line_;
      field.text += c;
      ++pos_;
    }
    // Only blanks may follow the closing quote before the separator.
    skip_blanks();
    if (pos_ < text_.size() && text_[pos_] != ',' && !is_line_end(text_[pos_])) {
      const std::size_t start = pos_;
      while (pos_ < text_.size() && text_[pos_] != ',' && !is_line_end(text_[pos_])) ++pos_;
      field.syntax_expected = "a comma or the end of the line after the closing quote";
      field.syntax_found = quote_cell(text_.substr(start, pos_ - start));
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// --- cells ---------------------------------------------------------------------------------

std::string cell_location(int line, std::size_t column_index, std::string_view name) {
  std::string location = "line " + std::to_string(line) + ", column " +
                         std::to_string(column_index + 1);
  if (!name.empty()) location += " (" + std::string(name) + ")";
  return location;
}

std::string column_location(std::size_t column_index, std::string_view name) {
  std::string location = "column " + std::to_string(column_index + 1);
  if (!name.empty()) location += " (" + std::string(name) + ")";
  return location;
}

// A finite number written in full (an optional leading '+'); nullopt otherwise ("nan", "inf",
// "1e999", "1,5", "abc").
std::optional<double> parse_number(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') {
    text.remove_prefix(1);
  }
  double value = 0;
  const char* const end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

// "1 field", "3 fields".
std::string count_of_fields(std::size_t count) {
  return std::to_string(count) + (count == 1 ? " field" : " fields");
}

bool is_whole(double value) { return value == std::floor(value); }

// Whether a parsed number satisfies the rule of its column.
bool in_range(Column column, double value) {
  switch (column) {
    case Column::slip: return value >= kSlipMin && value <= kSlipMax;
    case Column::vertical_load_N: return value > 0;
    case Column::slip_angle_deg:
      return value >= -kSlipAngleLimit_deg && value <= kSlipAngleLimit_deg;
    case Column::pass: return is_whole(value) && value >= 1 && value <= kMaxWholeNumber;
    case Column::trial:
      return is_whole(value) && value >= -kMaxWholeNumber && value <= kMaxWholeNumber;
    case Column::velocity_m_s: return value >= 0;
    default: return true;  // channels: any finite number
  }
}

bool is_required(Column column) {
  return column == Column::slip || column == Column::vertical_load_N;
}

// The number in one cell: nullopt if the cell is empty or bad (a bad or required-but-empty
// cell is reported).
std::optional<double> read_number_cell(const Field& field, Column column,
                                       const std::string& location, ErrorSink& sink) {
  const std::string expected(spec(column).expected);
  if (field.text.empty()) {
    if (is_required(column)) sink.add(location, expected, "nothing (the column is required)");
    return std::nullopt;
  }
  const std::optional<double> value = parse_number(field.text);
  if (!value) {
    sink.add(location, expected, quote_cell(field.text));
    return std::nullopt;
  }
  if (!in_range(column, *value)) {
    sink.add(location, expected, field.text);
    return std::nullopt;
  }
  return value;
}

// Stores one checked cell in the point.
void store_cell(const Field& field, Column column, const std::string& location,
                MeasuredPoint& point, ErrorSink& sink) {
  if (column == Column::wheel) {
    point.wheel = field.text;
    return;
  }
  const std::optional<double> value = read_number_cell(field, column, location, sink);
  if (!value) return;
  switch (column) {
    case Column::slip: point.slip = *value; break;
    case Column::vertical_load_N: point.vertical_load_N = *value; break;
    case Column::slip_angle_deg: point.slip_angle_deg = *value; break;
    case Column::pass: point.pass = static_cast<int>(*value); break;
    case Column::trial: point.trial = static_cast<int>(*value); break;
    case Column::velocity_m_s: point.velocity_m_s = *value; break;
    default: point.values[channel_index(*channel_of(column))] = *value; break;
  }
}

// --- header ----------------------------------------------------------------------------------

// The header mapped to known columns.
struct Header {
  std::vector<std::string> names;                  // per field, as written
  std::vector<std::optional<Column>> column_of;    // per field; nullopt: unknown or duplicate
  std::array<std::optional<std::size_t>, kColumnCount> field_of;  // per known column
};

Header read_header(const Record& record, ErrorSink& sink) {
  Header header;
  const std::string valid = valid_column_list();
  for (std::size_t i = 0; i < record.fields.size(); ++i) {
    const Field& field = record.fields[i];
    header.names.push_back(field.text);
    header.column_of.emplace_back();
    const std::string location = cell_location(field.line, i, field.text);
    if (!field.syntax_expected.empty()) {
      sink.add(location, field.syntax_expected, field.syntax_found);
      continue;
    }
    const std::optional<Column> column = find_column(field.text);
    if (!column) {
      sink.add(location, "one of the columns " + valid,
               field.text.empty() ? std::string("an empty column name")
                                  : "the unknown column " + quote_cell(field.text));
      continue;
    }
    auto& first = header.field_of[static_cast<std::size_t>(*column)];
    if (first) {
      sink.add(location, "each column at most once",
               "a second " + quote_cell(field.text) + " column (the first is column " +
                   std::to_string(*first + 1) + ")");
      continue;
    }
    first = i;
    header.column_of.back() = column;
  }

  // Required columns and at least one channel.
  std::string present;
  for (const std::string& name : header.names) present += (present.empty() ? "" : ", ") + name;
  const std::string found = "the columns " + present;
  for (const Column column : {Column::slip, Column::vertical_load_N}) {
    if (!header.field_of[static_cast<std::size_t>(column)]) {
      sink.add("line 1", "the required column " + std::string(spec(column).name), found);
    }
  }
  bool any_channel = false;
  for (const ColumnSpec& column : kColumns) {
    if (channel_of(column.column) && header.field_of[static_cast<std::size_t>(column.column)]) {
      any_channel = true;
    }
  }
  if (!any_channel) {
    sink.add("line 1", "at least one measured column of " + channel_column_list(), found);
  }
  return header;
}

}  // namespace

std::string_view to_string(Channel channel) {
  switch (channel) {
    case Channel::drawbar_pull_N: return "drawbar_pull_N";
    case Channel::torque_Nm: return "torque_Nm";
    case Channel::sinkage_m: return "sinkage_m";
    case Channel::lateral_force_N: return "lateral_force_N";
  }
  return "unknown channel";
}

MeasuredData parse_measured_csv(std::string_view text, const std::string& file_label) {
  ErrorSink sink(file_label);
  MeasuredData data;
  data.file = file_label;

  // Byte order mark, records, trailing blank lines.
  constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
  if (text.starts_with(kUtf8Bom)) text.remove_prefix(kUtf8Bom.size());
  std::vector<Record> records = CsvSplitter(text).split();
  while (!records.empty() && records.back().blank()) records.pop_back();

  // Header.
  const std::string header_expected = "a header row naming the columns (slip, vertical_load_N "
                                      "and at least one of " + channel_column_list() + ")";
  if (records.empty()) {
    sink.add("line 1", header_expected, "an empty file");
    sink.throw_if_any();
  }
  if (records.front().blank()) {
    sink.add("line 1", header_expected, "an empty line");
    sink.throw_if_any();
  }
  const Header header = read_header(records.front(), sink);
  for (std::size_t c = 0; c < kColumnCount; ++c) {
    if (const auto channel = channel_of(kColumns[c].column)) {
      data.has_channel[channel_index(*channel)] = header.field_of[c].has_value();
    }
  }
  if (records.size() == 1) {
    sink.add("line 2", "at least one data row after the header", "only the header");
  }

  // Rows: field count first, then every cell of a known column.
  const std::size_t field_count = header.names.size();
  const std::string count_expected = count_of_fields(field_count) + ", one per header column";
  std::vector<bool> column_has_text(field_count, false);
  bool any_complete_row = false;
  for (std::size_t r = 1; r < records.size(); ++r) {
    const Record& record = records[r];
    const std::string row_location = "line " + std::to_string(record.line);
    if (record.blank()) {
      sink.add(row_location, count_expected, "an empty line");
      continue;
    }
    if (record.fields.size() != field_count) {
      sink.add(row_location, count_expected, count_of_fields(record.fields.size()));
      continue;
    }
    any_complete_row = true;
    MeasuredPoint point;
    point.line = record.line;
    for (std::size_t i = 0; i < field_count; ++i) {
      const Field& field = record.fields[i];
      if (!field.text.empty()) column_has_text[i] = true;
      const std::optional<Column> column = header.column_of[i];
      if (!column) continue;
      const std::string location = cell_location(field.line, i, header.names[i]);
      if (!field.syntax_expected.empty()) {
        sink.add(location, field.syntax_expected, field.syntax_found);
        continue;
      }
      store_cell(field, *column, location, point, sink);
    }
    data.points.push_back(std::move(point));
  }

  // A channel column must hold at least one value.
  if (any_complete_row) {
    for (std::size_t i = 0; i < field_count; ++i) {
      const std::optional<Column> column = header.column_of[i];
      if (column && channel_of(*column) && !column_has_text[i]) {
        sink.add(column_location(i, header.names[i]), "at least one value", "no values");
      }
    }
  }

  sink.throw_if_any();
  return data;
}

MeasuredData read_measured_csv(const std::filesystem::path& path) {
  ErrorSink sink(path.string());
  const std::string expected = "a readable CSV file of measured data";
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    sink.add("", expected, "no such file");
    sink.throw_if_any();
  }
  if (std::filesystem::is_directory(path, error)) {
    sink.add("", expected, "a directory");
    sink.throw_if_any();
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    sink.add("", expected, "a file that cannot be opened");
    sink.throw_if_any();
  }
  std::ostringstream text;
  text << stream.rdbuf();
  if (stream.bad()) {
    sink.add("", expected, "a file that cannot be read");
    sink.throw_if_any();
  }
  return parse_measured_csv(text.str(), path.string());
}

}  // namespace roverlab::diagnose
