// run, check and soils commands (see run_command.hpp).
#include "app/run_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include <csignal>
#include <signal.h>
#include <unistd.h>

#include "app/overrides.hpp"
#include "engine/terramechanics/builtin_soils.hpp"
#include "results_schema/csv_summary.hpp"
#include "results_schema/hdf5_handle.hpp"
#include "results_schema/journal.hpp"
#include "results_schema/merge.hpp"
#include "results_schema/results_file.hpp"
#include "studies/model_fields.hpp"
#include "studies/study.hpp"
#include "sweep/case_runner.hpp"
#include "sweep/sweep_study.hpp"
#include "roverlab/version.hpp"

namespace roverlab::app {
namespace {

using studies::CaseStatus;
using studies::Study;

// A checkpoint (rewriting the HDF5 file from the records) waits at least this many times its
// own duration, so checkpoints stay below ~2 % of the run.
constexpr double kCheckpointCostFactor = 50.0;

// SIGINT (Ctrl-C) while cases run: a flag the scheduler reads; the previous handler is put
// back afterwards. Signals need process-wide state: this flag is the only one here.
std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

class StopOnInterrupt {
 public:
  StopOnInterrupt() {
    g_interrupted.store(false);
    struct sigaction action {};
    action.sa_handler = on_interrupt;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &previous_);
  }
  ~StopOnInterrupt() { sigaction(SIGINT, &previous_, nullptr); }
  StopOnInterrupt(const StopOnInterrupt&) = delete;
  StopOnInterrupt& operator=(const StopOnInterrupt&) = delete;
  [[nodiscard]] const std::atomic<bool>& flag() const { return g_interrupted; }

 private:
  struct sigaction previous_ {};
};
// Rows of the stdout summary table before it is cut.
constexpr std::size_t kSummaryRows = 20;

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::ostringstream text;
  text << std::put_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  return text.str();
}

std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "unknown";
  return buffer;
}

struct LoadedStudy {
  studies::StudySource source;
  std::unique_ptr<Study> study;
};

// Reads, overrides, parses; InputErrors propagate.
LoadedStudy load(const std::optional<std::string>& file, const std::vector<std::string>& overrides,
                 long long max_cases) {
  LoadedStudy loaded;
  loaded.source = file ? studies::read_study_file(*file) : studies::default_study_source();
  input::Json document = input::parse_json_text(loaded.source.text, loaded.source.path);
  apply_overrides(document, overrides);  // --set applies before the sweep expansion
  loaded.study = sweep::parse_study_or_sweep(document, loaded.source.path, max_cases);
  return loaded;
}

void print_input_errors(const input::InputErrors& errors, std::ostream& err) {
  err << "roverlab: " << errors.errors().size() << " error"
      << (errors.errors().size() == 1 ? "" : "s") << " in the input:\n";
  for (const input::InputError& e : errors.errors()) err << "  " << e.format() << '\n';
}

bool too_many_cases(const Study& study, long long max_cases, std::ostream& err) {
  if (static_cast<long long>(study.case_count()) <= max_cases) return false;
  err << "roverlab: the study has " << study.case_count() << " cases, more than --max-cases "
      << max_cases << "; raise --max-cases or split the sweep with --shard\n";
  return true;
}

std::string cell_text(const Study& study, const studies::CsvColumn& column,
                      const std::vector<double>& parameters, const std::vector<std::string>& labels,
                      const std::vector<double>& metrics) {
  switch (column.source) {
    case studies::CsvColumn::Source::parameter: return results::csv_number(parameters[column.index]);
    case studies::CsvColumn::Source::label: return labels[column.index];
    case studies::CsvColumn::Source::metric: return results::csv_number(metrics[column.index]);
  }
  (void)study;
  return "";
}

// Removes a partly written temporary file after a write error: a regular file, or a symbolic
// link (only the link); never what else may stand at the path (a device).
void remove_partial_file(const std::filesystem::path& path) {
  std::error_code ignored;
  const auto type = std::filesystem::symlink_status(path, ignored).type();
  if (type == std::filesystem::file_type::regular || type == std::filesystem::file_type::symlink) {
    std::filesystem::remove(path, ignored);
  }
}

std::string default_output(const std::optional<std::string>& study_file) {
  if (!study_file) return "default_study.h5";
  return std::filesystem::path(*study_file).stem().string() + ".h5";
}

}  // namespace

int run_command(const RunArguments& args, std::ostream& out, std::ostream& err) {
  LoadedStudy loaded;
  try {
    // --max-cases bounds what this process runs: with --shard K/N, the shard's share.
    const long long study_limit =
        args.max_cases > std::numeric_limits<long long>::max() / std::max(args.shard_count, 1)
            ? std::numeric_limits<long long>::max()
            : args.max_cases * std::max(args.shard_count, 1);
    loaded = load(args.study_file, args.overrides, study_limit);
  } catch (const input::InputErrors& errors) {
    print_input_errors(errors, err);
    return kExitBadInput;
  }
  const Study& study = *loaded.study;
  {
    sweep::RunOptions shard_options;
    shard_options.shard_index = args.shard_index;
    shard_options.shard_count = args.shard_count;
    const auto share = static_cast<long long>(sweep::shard_case_count(study.case_count(), shard_options));
    if (share > args.max_cases) {
      err << "roverlab: this run would take " << share << " cases, more than --max-cases "
          << args.max_cases << "; raise --max-cases or split the sweep with --shard\n";
      return kExitBadInput;
    }
  }

  const std::filesystem::path output = args.output_h5.value_or(default_output(args.study_file));
  const std::filesystem::path journal_path = output.string() + ".journal";
  const auto started = std::chrono::steady_clock::now();
  results::Provenance provenance;
  provenance.version = kVersion;
  provenance.git_revision = kGitRevision;
  provenance.host = host_name();
  provenance.started_utc = utc_now();
  sweep::RunOptions thread_options;
  thread_options.threads = args.threads;
  provenance.threads = sweep::resolved_thread_count(thread_options);

  results::ResultsHeader header;
  header.study_type = std::string(study.type());
  header.input_path = loaded.source.path;
  header.input_json = loaded.source.text;
  header.resolved_json = study.resolved().dump(2);
  header.parameter_columns = study.parameter_columns();
  header.label_columns = study.label_columns();
  header.metric_columns = study.metric_columns();
  header.series_columns = study.series_columns();
  // The journal belongs to this study and shard only.
  const std::string fingerprint = results::fingerprint_of(
      header.input_json + '\n' + header.resolved_json + "\nshard " +
      std::to_string(args.shard_index) + "/" + std::to_string(args.shard_count));

  // Resume: the cases of an interrupted run, from its journal.
  std::vector<results::JournalRecord> records;
  bool resuming = false;
  std::error_code exists_error;
  const bool journal_exists = std::filesystem::exists(journal_path, exists_error);
  if (!args.resume && journal_exists) {
    err << "roverlab: " << journal_path.string()
        << " holds the finished cases of an interrupted run; continue it with --resume, or "
           "delete the journal to start over\n";
    return kExitBadInput;
  }
  if (args.resume && journal_exists) {
    try {
      results::JournalContents previous = results::read_journal(journal_path);
      if (previous.fingerprint != fingerprint) {
        err << "roverlab: " << journal_path.string()
            << " belongs to a different study or shard; run without --resume to start over\n";
        return kExitBadInput;
      }
      records = std::move(previous.records);
      resuming = true;
    } catch (const std::exception& error) {
      err << "roverlab: cannot resume: " << error.what() << '\n';
      return kExitInternal;
    }
  }

  sweep::RunOptions run_options;
  run_options.threads = args.threads;
  run_options.shard_index = args.shard_index;
  run_options.shard_count = args.shard_count;
  const std::size_t total = sweep::shard_case_count(study.case_count(), run_options);
  for (const auto& r : records) run_options.done_ids.push_back(static_cast<std::size_t>(r.case_id));
  const std::size_t previously_done = records.size();

  // Results file from the records so far, written to a temporary file and renamed over the
  // output: the output is always a complete, readable file (README "Crash safety"). The
  // records in memory hold no series: each is read back from its journal line, so memory stays
  // small and a resumed run's file equals an uninterrupted run's.
  const std::filesystem::path temporary = output.string() + ".tmp";
  auto write_results = [&](std::vector<results::JournalRecord> sorted, bool final) {
    std::sort(sorted.begin(), sorted.end(),
              [](const auto& a, const auto& b) { return a.case_id < b.case_id; });
    {
      std::optional<results::JournalSeriesReader> series_reader;
      if (!header.series_columns.empty()) series_reader.emplace(journal_path);
      auto writer = results::ResultsWriter::create(temporary, header);
      // The study's part of each record (~10 us of JSON per case) on the worker threads, the
      // series and the HDF5 writes on this one, in case order; at a checkpoint the workers are
      // running cases, so it is all done here.
      std::size_t written = 0;
      sweep::ordered_parallel_map<results::CaseRecord>(
          sorted.size(), final ? provenance.threads : 0,
          [&](std::size_t k) {
            const auto& r = sorted[k];
            const auto id = static_cast<std::size_t>(r.case_id);
            results::CaseRecord record;
            record.case_id = r.case_id;
            record.status = r.status;
            record.message = r.message;
            record.parameters = study.case_parameters(id);
            record.labels = study.case_labels(id);
            record.metrics = r.metrics;
            record.resolved_case_json = study.case_resolved(id).dump();
            record.wall_time_s = r.wall_time_s;
            return record;
          },
          [&](results::CaseRecord& record) {
            const auto& r = sorted[written++];
            if (r.series_samples > 0) record.series = series_reader->read(r.line_offset, r.case_id);
            writer.append(record);
          });
      results::Provenance p = provenance;
      p.finished_utc = final ? utc_now() : "";
      p.total_wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      writer.close(p);
    }
    std::filesystem::rename(temporary, output);
    return sorted;
  };

  std::size_t failures = 0;
  for (const auto& r : records) failures += r.status != CaseStatus::ok;
  std::size_t skipped = 0;
  StopOnInterrupt stop_on_interrupt;
  run_options.stop = &stop_on_interrupt.flag();
  try {
    results::JournalWriter journal(journal_path, fingerprint, resuming);
    write_results(records, false);  // the output exists and is readable from the start
    auto next_checkpoint = std::chrono::steady_clock::now() +
                           std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(args.checkpoint_s));
    std::size_t done = previously_done;
    skipped = sweep::run_cases(study, run_options, [&](const sweep::FinishedCase& finished) {
      results::JournalRecord record;
      record.case_id = static_cast<std::int64_t>(finished.index);
      record.status = finished.outcome.status;
      record.message = finished.outcome.message;
      record.metrics = finished.outcome.metrics;
      record.wall_time_s = finished.wall_time_s;
      record.series = finished.outcome.series;
      // Before anything else: a kill now keeps this case. The series stays in the journal only.
      record.line_offset = journal.append(record);
      record.series_samples = record.series.samples();
      record.series = {};
      failures += record.status != CaseStatus::ok;
      records.push_back(std::move(record));
      ++done;
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_checkpoint) {
        // Checkpoint cost stays a small share of the run: wait at least 50x its duration.
        journal.sync();
        write_results(records, false);
        const auto after = std::chrono::steady_clock::now();
        const std::chrono::duration<double> cost = after - now;
        next_checkpoint =
            after + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::max(std::chrono::duration<double>(args.checkpoint_s),
                                 kCheckpointCostFactor * cost));
      }
      if (args.progress) {
        const double elapsed = std::chrono::duration<double>(now - started).count();
        const double rate =
            elapsed > 0 ? static_cast<double>(done - previously_done) / elapsed : 0.0;
        const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
        err << "\r" << done << "/" << total << " cases, " << std::fixed << std::setprecision(1)
            << rate << " cases/s, ETA " << eta << " s, " << failures << " failed   "
            << std::defaultfloat << std::flush;
      }
    });
    if (args.progress) err << '\n';
    journal.sync();
    records = write_results(records, skipped == 0);
    if (args.csv) {
      const std::filesystem::path csv_temporary = *args.csv + ".tmp";
      std::vector<std::string> names;
      for (const auto& column : study.csv_columns()) names.push_back(column.header);
      results::CsvWriter csv(csv_temporary, names);
      for (const auto& r : records) {
        const auto id = static_cast<std::size_t>(r.case_id);
        const std::vector<double> parameters = study.case_parameters(id);
        const std::vector<std::string> labels = study.case_labels(id);
        std::vector<results::CsvCell> cells;
        for (const auto& column : study.csv_columns()) {
          results::CsvCell cell;
          if (column.source == studies::CsvColumn::Source::label) {
            cell.is_text = true;
            cell.text = labels[column.index];
          } else {
            cell.number = column.source == studies::CsvColumn::Source::parameter
                              ? parameters[column.index]
                              : r.metrics[column.index];
          }
          cells.push_back(cell);
        }
        csv.row(cells);
      }
      csv.close();
      std::filesystem::rename(csv_temporary, *args.csv);
    }
    if (skipped == 0) std::filesystem::remove(journal_path);  // complete: nothing to resume
  } catch (const std::exception& error) {
    // HDF5, journal, CSV or file-system errors (unwritable path, full disk): the output keeps
    // its last complete checkpoint, never a partial file; the partial temporary files go, and
    // so does a journal this run started if it holds no case (nothing to resume).
    remove_partial_file(temporary);
    if (args.csv) remove_partial_file(*args.csv + ".tmp");
    const bool journalled = records.size() > previously_done || resuming;
    if (!journalled) remove_partial_file(journal_path);
    // First line: what failed, where and why ("... for 'OUT.h5.tmp': No space left on
    // device"); HDF5's own stack, if any, last.
    const auto* hdf5 = dynamic_cast<const results::Hdf5Error*>(&error);
    if (hdf5 != nullptr) {
      err << "roverlab: cannot write results: " << hdf5->operation() << " failed for '"
          << hdf5->path() << "'" << (hdf5->detail().empty() ? "" : ": " + hdf5->detail())
          << '\n';
    } else {
      err << "roverlab: cannot write results: " << error.what() << '\n';
    }
    std::error_code ignored;
    if (std::filesystem::exists(output, ignored)) {
      err << "roverlab: " << output.string() << " is unchanged since its last complete checkpoint";
      if (journalled && std::filesystem::exists(journal_path, ignored)) {
        err << "; every case finished before the error is in " << journal_path.string()
            << " (make room, then run the same command with --resume)";
      }
      err << '\n';
    }
    if (hdf5 != nullptr && !hdf5->hdf5_stack().empty()) {
      err << "HDF5 error stack:\n" << hdf5->hdf5_stack() << '\n';
    }
    return kExitInternal;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  // One-screen summary.
  const std::vector<studies::CsvColumn> csv_columns = study.csv_columns();
  out << "roverlab " << kVersion << ": " << study.type() << " study from "
      << loaded.source.path << "\n";
  if (args.shard_count > 1) {
    out << "shard " << args.shard_index << "/" << args.shard_count << " of "
        << study.case_count() << " cases: ";
  }
  out << records.size() << " cases, " << (records.size() - failures) << " ok, " << failures
      << " failed, " << std::setprecision(3) << wall_s << " s on " << provenance.threads
      << " thread" << (provenance.threads == 1 ? "" : "s") << std::defaultfloat;
  if (previously_done > 0) out << " (" << previously_done << " resumed from the journal)";
  out << "\n";
  std::vector<std::size_t> widths;
  for (const auto& column : csv_columns) widths.push_back(std::max<std::size_t>(column.header.size(), 10));
  for (std::size_t c = 0; c < csv_columns.size(); ++c) {
    out << (c ? "  " : "") << std::setw(static_cast<int>(widths[c])) << csv_columns[c].header;
  }
  out << '\n';
  std::vector<std::string> failure_lines;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const auto& r = records[i];
    if (r.status != CaseStatus::ok && failure_lines.size() < kSummaryRows) {
      failure_lines.push_back("case " + std::to_string(r.case_id) + ": " +
                              std::string(results::to_string(r.status)) + ": " + r.message);
    }
    if (i >= kSummaryRows) continue;
    const auto id = static_cast<std::size_t>(r.case_id);
    const std::vector<double> parameters = study.case_parameters(id);
    const std::vector<std::string> labels = study.case_labels(id);
    for (std::size_t c = 0; c < csv_columns.size(); ++c) {
      std::string cell = cell_text(study, csv_columns[c], parameters, labels, r.metrics);
      // Shorten long round-trip numbers for the screen (the files keep full precision).
      char* end = nullptr;
      const double value = std::strtod(cell.c_str(), &end);
      if (!cell.empty() && end && *end == '\0') {
        std::ostringstream shown;
        shown << std::setprecision(5) << value;
        cell = shown.str();
      }
      out << (c ? "  " : "") << std::setw(static_cast<int>(widths[c])) << cell;
    }
    out << '\n';
  }
  if (records.size() > kSummaryRows) {
    out << "... " << (records.size() - kSummaryRows) << " more cases in the file\n";
  }
  for (const auto& line : failure_lines) out << "failed: " << line << '\n';
  out << "results: " << output.string() << (args.csv ? ", summary: " + *args.csv : std::string()) << '\n';
  if (skipped > 0) {
    out << "interrupted: " << records.size() << " of " << total << " cases done and kept; run "
        << "the same command with --resume to finish\n";
    return kExitCasesFailed;
  }
  return failures > 0 ? kExitCasesFailed : kExitOk;
}

bool parse_shard(const std::string& text, int& index, int& count) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return false;
  try {
    std::size_t used_k = 0, used_n = 0;
    const int k = std::stoi(text.substr(0, slash), &used_k);
    const int n = std::stoi(text.substr(slash + 1), &used_n);
    if (used_k != slash || used_n != text.size() - slash - 1 || k < 1 || n < 1 || k > n) {
      return false;
    }
    index = k;
    count = n;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

int merge_command(const std::string& output, const std::vector<std::string>& shards,
                  std::ostream& out, std::ostream& err) {
  try {
    const results::MergeSummary summary = results::merge_results(output, shards);
    out << "merged " << shards.size() << " shard files: " << summary.cases << " cases into "
        << output << '\n';
    if (!summary.missing_case_ids.empty()) {
      out << "warning: " << summary.missing_case_ids.size()
          << " case ids below the largest are missing (first: " << summary.missing_case_ids.front()
          << "); run the missing shards and merge again\n";
    }
    return kExitOk;
  } catch (const results::MergeError& error) {
    err << "roverlab merge: " << error.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& error) {
    err << "roverlab merge: " << error.what() << '\n';
    return kExitInternal;
  }
}

int check_command(const CheckArguments& args, std::ostream& out, std::ostream& err) {
  LoadedStudy loaded;
  try {
    loaded = load(args.study_file, args.overrides, args.max_cases);
  } catch (const input::InputErrors& errors) {
    print_input_errors(errors, err);
    return kExitBadInput;
  }
  const Study& study = *loaded.study;
  out << loaded.source.path << ": valid " << study.type() << " study, " << study.case_count()
      << " case" << (study.case_count() == 1 ? "" : "s") << '\n';
  constexpr std::size_t kShownCases = 5;
  const auto& columns = study.parameter_columns();
  for (std::size_t i = 0; i < std::min(kShownCases, study.case_count()); ++i) {
    out << "  case " << i << ":";
    const std::vector<double> values = study.case_parameters(i);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      out << ' ' << columns[c].name << '=' << results::csv_number(values[c]);
    }
    const std::vector<std::string> labels = study.case_labels(i);
    for (std::size_t c = 0; c < labels.size(); ++c) {
      out << ' ' << study.label_columns()[c].name << '=' << labels[c];
    }
    out << '\n';
  }
  if (too_many_cases(study, args.max_cases, err)) return kExitBadInput;
  return kExitOk;
}

int soils_command(bool json, std::ostream& out) {
  if (json) {
    input::Json list = input::Json::array();
    for (const auto& soil : terramechanics::builtin_soils()) {
      studies::SoilSpec spec{std::string(soil.name), soil.parameters};
      list.push_back({{"name", soil.name},
                      {"description", soil.description},
                      {"source", soil.source},
                      {"parameters", studies::soil_json(spec)}});
    }
    out << list.dump(2) << '\n';
    return kExitOk;
  }
  out << "Built-in soils (SI; use the name as \"soil\" or as \"base\" of a soil object):\n";
  for (const auto& soil : terramechanics::builtin_soils()) {
    const auto& p = soil.parameters;
    out << "\n" << soil.name << " — " << soil.description << "\n";
    out << std::setprecision(6) << "  n " << p.n << ", k_c " << p.k_c << " N/m^(n+1), k_phi "
        << p.k_phi << " N/m^(n+2), c " << p.cohesion_Pa << " Pa, phi "
        << p.friction_angle_rad * 180.0 / 3.141592653589793 << " deg, K_x "
        << p.shear_modulus_m << " m, K_y " << p.lateral_shear_modulus_m << " m, rho "
        << p.density_kg_m3 << " kg/m^3";
    if (std::isfinite(p.adhesion_limit)) out << ", mu " << p.adhesion_limit;
    if (std::isfinite(p.rolling_resistance_coefficient)) {
      out << ", rolling resistance " << p.rolling_resistance_coefficient;
    }
    out << "\n  source: " << soil.source << "\n";
  }
  return kExitOk;
}

}  // namespace roverlab::app
