// Measured single-wheel data: the CSV reader behind `roverlab diagnose --measured DATA.csv` and the
// validation tests (docs/file-formats.md "Measured data"). One row is one steady-state test point
// (slip, vertical load, optional slip angle, pass, trial, velocity, wheel label) with the measured
// channels drawbar pull, torque, sinkage and lateral force; empty cells are missing
// values. The reader is strict: it collects every problem of the file (unknown or duplicate
// columns, non-numeric cells, values out of range, rows with the wrong number of fields, ...)
// and throws them together as input::InputErrors. Errors carry a location in the pointer field,
// "line L, column C (name)", instead of a JSON Pointer. Columns carry their unit in the name,
// so the expected text of an error gives the range only ("a number > 0").
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/input_error.hpp"

namespace roverlab::diagnose {

/// The measured channels; the enumerator is the CSV column name (unit in the suffix).
enum class Channel {
  drawbar_pull_N,   // drawbar pull (net traction) [N]
  torque_Nm,        // driving torque at the axle [N m]
  sinkage_m,        // wheel sinkage [m]
  lateral_force_N,  // lateral (side) force [N]
};

/// Every channel, in the order of MeasuredPoint::values.
inline constexpr std::array<Channel, 4> kAllChannels = {
    Channel::drawbar_pull_N, Channel::torque_Nm, Channel::sinkage_m, Channel::lateral_force_N};

/// The CSV column name of a channel ("drawbar_pull_N", ...).
[[nodiscard]] std::string_view to_string(Channel channel);

/// Index of a channel in MeasuredPoint::values and MeasuredData::has_channel.
[[nodiscard]] constexpr std::size_t channel_index(Channel channel) {
  return static_cast<std::size_t>(channel);
}

/// One row of a measured-data file (one steady-state test point).
struct MeasuredPoint {
  double slip = 0;                      // longitudinal slip ratio [-], required, in [-1, 1]
  double vertical_load_N = 0;           // vertical load on the wheel [N], required, > 0
  double slip_angle_deg = 0;            // slip (steering) angle [deg], optional, in [-90, 90]
  int pass = 1;                         // pass number over the same rut, optional, >= 1
  std::optional<int> trial;             // trial id (repeat of a test), optional
  std::optional<double> velocity_m_s;   // forward velocity [m/s], optional, >= 0
  std::string wheel;                    // wheel label, optional ("" when absent)
  /// Measured value per channel (channel_index(Channel)), in the unit of the column name;
  /// NaN where the cell is empty or the column absent.
  std::array<double, 4> values = {
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
      std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  int line = 0;                         // 1-based line of the row in the file (header is line 1)

  [[nodiscard]] double value(Channel channel) const { return values[channel_index(channel)]; }
};

/// The points of one measured-data file, in file order.
struct MeasuredData {
  std::string file;                     // the file label given to the reader
  std::vector<MeasuredPoint> points;    // at least one
  /// Whether the file has the channel's column (channel_index(Channel)); a present column has at
  /// least one value.
  std::array<bool, 4> has_channel = {false, false, false, false};
};

/// Reads a measured-data CSV file. Throws input::InputErrors with every error of the file at
/// once, or one error naming the file if it cannot be read.
[[nodiscard]] MeasuredData read_measured_csv(const std::filesystem::path& path);

/// Parses measured-data CSV text; `file_label` names the source in MeasuredData::file and in
/// every error. Same rules and errors as read_measured_csv.
///
/// Format: a header row (line 1) naming the columns, then one row per point. Columns: `slip`
/// and `vertical_load_N` (required), at least one of `drawbar_pull_N`, `torque_Nm`,
/// `sinkage_m`, `lateral_force_N`, and optionally `slip_angle_deg`, `pass`, `trial`,
/// `velocity_m_s`, `wheel`, in any order. RFC 4180 quoting (quoted fields may hold commas,
/// doubled quotes and line breaks), LF or CRLF line endings, a UTF-8 byte order mark and
/// trailing blank lines are accepted; spaces and tabs around a field are ignored. Numbers are
/// read locale-independently (std::from_chars, an optional leading '+'); "nan" and "inf" are
/// errors.
[[nodiscard]] MeasuredData parse_measured_csv(std::string_view text,
                                              const std::string& file_label);

}  // namespace roverlab::diagnose
