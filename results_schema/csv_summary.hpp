// The --csv summary: one row per case, the columns a study chooses (for single_wheel the
// measured-data columns of docs/file-formats.md, so a simulated curve feeds `roverlab
// diagnose` as is).
// Numbers in shortest round-trip form; NaN (a failed case's metrics) as an empty field.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace roverlab::results {

/// A cell is a number or text.
struct CsvCell {
  double number = 0.0;
  std::string text;
  bool is_text = false;
};

class CsvWriter {
 public:
  /// Opens (truncates) the file and writes the header; throws std::runtime_error on failure.
  CsvWriter(const std::filesystem::path& path, const std::vector<std::string>& header);
  /// Writes one row (same length as the header); throws std::runtime_error on I/O failure.
  void row(const std::vector<CsvCell>& cells);
  /// Flushes and closes; throws std::runtime_error if the data could not be written.
  void close();

 private:
  std::filesystem::path path_;
  std::ofstream stream_;
  std::size_t columns_;
};

/// A number in its shortest round-trip decimal form ("" for NaN).
[[nodiscard]] std::string csv_number(double value);
/// Quotes a text field if it holds a comma, quote or newline (RFC 4180).
[[nodiscard]] std::string csv_text(const std::string& value);

}  // namespace roverlab::results
