// Shard merge (see merge.hpp).
#include "results_schema/merge.hpp"

#include <algorithm>
#include <set>

#include "results_schema/results_file.hpp"

namespace roverlab::results {
namespace {

bool same_columns(const std::vector<ColumnInfo>& a, const std::vector<ColumnInfo>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].name != b[i].name || a[i].unit != b[i].unit) return false;
  }
  return true;
}

// The merged file is sealed: it vouches for its bytes, so its shards must have been checked.
void require_verified(Integrity integrity, const std::string& shard) {
  if (integrity == Integrity::verified) return;
  const std::string why =
      integrity == Integrity::unsealed
          ? "its writer did not close it (the run crashed, or it is a copy of a file being "
            "written), so it may be incomplete"
          : "it was written by a roverlab older than results schema version " +
                std::to_string(kFirstSealedSchemaVersion) + ", before files carried one";
  throw MergeError(shard + " has no integrity block to check (" + why +
                   "); merge joins only verified shards: run the shard again with this roverlab");
}

}  // namespace

MergeSummary merge_results(const std::filesystem::path& output,
                           const std::vector<std::string>& shards) {
  if (shards.empty()) throw MergeError("no shard files given");
  std::vector<ResultsFile> files;
  // Every shard's raw bytes first (CorruptResultsError for a damaged one), before HDF5 reads
  // any of them.
  for (const std::string& shard : shards) require_verified(check_results_file(shard), shard);
  for (const std::string& shard : shards) files.push_back(read_results(shard));
  const ResultsHeader& header = files.front().header;
  for (std::size_t f = 1; f < files.size(); ++f) {
    const ResultsHeader& other = files[f].header;
    std::string what;
    if (other.study_type != header.study_type) what = "study type";
    else if (other.input_json != header.input_json) what = "input file";
    else if (other.resolved_json != header.resolved_json) what = "resolved study";
    else if (!same_columns(other.parameter_columns, header.parameter_columns) ||
             !same_columns(other.label_columns, header.label_columns) ||
             !same_columns(other.metric_columns, header.metric_columns)) what = "columns";
    else if (!same_columns(other.series_columns, header.series_columns)) what = "series channels";
    if (!what.empty()) {
      throw MergeError(shards[f] + " does not belong with " + shards.front() + ": its " + what +
                       " differs");
    }
  }
  // Cases by id, each once.
  std::vector<const CaseRecord*> cases;
  for (const auto& file : files) {
    for (const auto& record : file.cases) cases.push_back(&record);
  }
  std::sort(cases.begin(), cases.end(),
            [](const CaseRecord* a, const CaseRecord* b) { return a->case_id < b->case_id; });
  for (std::size_t i = 1; i < cases.size(); ++i) {
    if (cases[i]->case_id == cases[i - 1]->case_id) {
      throw MergeError("case " + std::to_string(cases[i]->case_id) +
                       " is in more than one shard (were the same shards given twice?)");
    }
  }
  MergeSummary summary;
  summary.cases = cases.size();
  std::int64_t expected = 0;
  for (const CaseRecord* record : cases) {
    for (; expected < record->case_id; ++expected) summary.missing_case_ids.push_back(expected);
    expected = record->case_id + 1;
  }

  ResultsWriter writer = ResultsWriter::create(output, header);
  for (const CaseRecord* record : cases) writer.append(*record);
  Provenance provenance;
  std::set<std::string> hosts;
  for (const auto& file : files) {
    if (!file.provenance) continue;
    const Provenance& p = *file.provenance;
    if (provenance.version.empty()) provenance = p;
    hosts.insert(p.host);
    provenance.threads = std::max(provenance.threads, p.threads);
    provenance.started_utc = std::min(provenance.started_utc, p.started_utc);
    provenance.finished_utc = std::max(provenance.finished_utc, p.finished_utc);
  }
  provenance.total_wall_time_s = 0.0;
  for (const auto& file : files) {
    if (file.provenance) provenance.total_wall_time_s += file.provenance->total_wall_time_s;
  }
  provenance.host.clear();
  for (const auto& host : hosts) provenance.host += (provenance.host.empty() ? "" : ",") + host;
  writer.close(provenance);
  return summary;
}

}  // namespace roverlab::results
