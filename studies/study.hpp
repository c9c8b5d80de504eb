// The study interface every study type implements, and the entry points that turn a study
// file into a Study. A Study is immutable after parsing (the MuJoCo model/data split: the
// study is the model, each run_case call makes its own data), so one Study is shared by all
// worker threads and run_case(i) is a pure function of i.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/json_fields.hpp"
#include "results_schema/results_file.hpp"

namespace roverlab::studies {

using results::CaseSeries;
using results::CaseStatus;
using results::ColumnInfo;

/// What one case produced. Metrics follow Study::metric_columns(); NaN where not applicable.
struct CaseOutcome {
  CaseStatus status = CaseStatus::ok;
  std::string message;  // empty when ok; names the failure, the simulated time and body if any
  std::vector<double> metrics;
  /// The case's time series, channels in Study::series_columns() order (each as long as
  /// time_s); empty when the study records none for this case, and always for a failed case.
  CaseSeries series;
};

/// One column of the --csv summary: its header and where its values come from.
struct CsvColumn {
  enum class Source { parameter, label, metric };
  std::string header;
  Source source = Source::parameter;
  std::size_t index = 0;
};

class Study {
 public:
  virtual ~Study() = default;

  /// The study type key ("single_wheel", ...).
  [[nodiscard]] virtual std::string_view type() const = 0;
  /// The whole study fully resolved: defaults filled, SI units, names expanded.
  [[nodiscard]] virtual input::Json resolved() const = 0;
  [[nodiscard]] virtual std::size_t case_count() const = 0;

  [[nodiscard]] virtual const std::vector<ColumnInfo>& parameter_columns() const = 0;
  [[nodiscard]] virtual const std::vector<ColumnInfo>& label_columns() const = 0;
  [[nodiscard]] virtual const std::vector<ColumnInfo>& metric_columns() const = 0;
  /// Channels of the per-case time series (name, unit, description), fixed for the whole
  /// study (every case records these or nothing); empty when the study records no series.
  [[nodiscard]] virtual const std::vector<ColumnInfo>& series_columns() const = 0;
  /// The --csv summary columns, in order.
  [[nodiscard]] virtual std::vector<CsvColumn> csv_columns() const = 0;

  /// Inputs of case i (0 <= i < case_count()).
  [[nodiscard]] virtual std::vector<double> case_parameters(std::size_t i) const = 0;
  [[nodiscard]] virtual std::vector<std::string> case_labels(std::size_t i) const = 0;
  [[nodiscard]] virtual input::Json case_resolved(std::size_t i) const = 0;

  /// Runs case i. Thread-safe and deterministic; never throws: a failure is an outcome.
  [[nodiscard]] virtual CaseOutcome run_case(std::size_t i) const = 0;
};

/// Where a study came from: its path (for messages) and its text verbatim.
struct StudySource {
  std::string path;
  std::string text;
};

/// Parses and validates a study document; throws input::InputErrors listing every error.
[[nodiscard]] std::unique_ptr<Study> parse_study(const input::Json& document,
                                                 const std::string& file);
/// Reads, parses and validates a study file (unreadable file: InputErrors too).
[[nodiscard]] std::unique_ptr<Study> load_study(const StudySource& source);
/// Reads a file's text; throws input::InputErrors naming the file if it cannot be read.
[[nodiscard]] StudySource read_study_file(const std::filesystem::path& path);
/// The built-in default study (the quick start's main job): the ExoMars maximum slope driving
/// and walking on two soils, studies/examples/exomars_max_slope.json.
[[nodiscard]] StudySource default_study_source();
/// The study type keys known to parse_study.
[[nodiscard]] std::vector<std::string> study_types();

}  // namespace roverlab::studies
