// Tests of the streaming reader and merge: ResultsReader returns, block by block, exactly the
// rows read_results returns whatever the block size and series limit; merging shards of many
// cases (ids dealt round-robin as `--shard K/N` does, or in contiguous ranges), with series of
// very different lengths so that blocks end on row and on sample limits, gives exactly the
// cases of the unsharded file.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "results_schema/merge.hpp"
#include "results_schema/results_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::results {
namespace {

namespace fs = std::filesystem;

// Cases of the merged sweep: several 4096-row blocks and a tail.
constexpr std::int64_t kCaseCount = 12000;
// Every kLongSeriesEvery-th case has a long series (kLongSeriesSamples samples), more than a
// merge block's sample limit for three shards, so blocks also end on the sample limit.
constexpr std::int64_t kLongSeriesEvery = 997;
constexpr int kLongSeriesSamples = 30000;

ResultsHeader sweep_header() {
  ResultsHeader header;
  header.study_type = "slope_climb";
  header.input_path = "sweep.json";
  header.input_json = "{}\n";
  header.resolved_json = R"({"study":"slope_climb"})";
  header.parameter_columns = {{"slope_deg", "deg", "slope"}};
  header.label_columns = {{"soil", "", "soil name"}};
  header.metric_columns = {{"progress_m", "m", "progress"}, {"energy_J", "J", "energy"}};
  header.series_columns = {{"mean_slip", "-", "mean slip"}, {"com_x_m", "m", "centre of mass x"}};
  return header;
}

CaseRecord sweep_case(std::int64_t id) {
  CaseRecord record;
  record.case_id = id;
  const double x = static_cast<double>(id);
  record.parameters = {0.001 * x};
  record.labels = {"soil " + std::to_string(id % 5)};
  record.resolved_case_json = "{\"case\":" + std::to_string(id) + "}";
  record.wall_time_s = 1e-3 * x;
  if (id % 11 == 4) {
    record.status = CaseStatus::failed_time_limit;
    record.message = "ran out of time at case " + std::to_string(id);
    record.metrics = {std::nan(""), std::nan("")};
    return record;
  }
  record.metrics = {0.5 * x, -x};
  const int samples = id % kLongSeriesEvery == 0 ? kLongSeriesSamples : static_cast<int>(id % 7);
  record.series.channels.assign(2, {});
  for (int k = 0; k < samples; ++k) {
    record.series.time_s.push_back(0.01 * k);
    record.series.channels[0].push_back(1e-4 * x + 1e-6 * k);
    record.series.channels[1].push_back(x - 0.5 * k);
  }
  return record;
}

void write_cases(const fs::path& path, const std::vector<std::int64_t>& ids) {
  ResultsWriter writer = ResultsWriter::create(path, sweep_header());
  for (const std::int64_t id : ids) writer.append(sweep_case(id));
  Provenance provenance;
  provenance.version = "0.1.0";
  provenance.host = "node-" + path.stem().string();
  writer.close(provenance);
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  }
  return true;
}

// Every field of every case, bit for bit; stops at the first difference.
void expect_same_cases(const std::vector<CaseRecord>& expected,
                       const std::vector<CaseRecord>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const CaseRecord& e = expected[i];
    const CaseRecord& a = actual[i];
    ASSERT_EQ(e.case_id, a.case_id) << "row " << i;
    ASSERT_EQ(e.status, a.status) << "row " << i;
    ASSERT_EQ(e.message, a.message) << "row " << i;
    ASSERT_EQ(e.labels, a.labels) << "row " << i;
    ASSERT_EQ(e.resolved_case_json, a.resolved_case_json) << "row " << i;
    ASSERT_TRUE(same_bits(e.parameters, a.parameters)) << "row " << i;
    ASSERT_TRUE(same_bits(e.metrics, a.metrics)) << "row " << i;
    ASSERT_TRUE(same_bits({e.wall_time_s}, {a.wall_time_s})) << "row " << i;
    ASSERT_TRUE(same_bits(e.series.time_s, a.series.time_s)) << "row " << i;
    ASSERT_EQ(e.series.channels.size(), a.series.channels.size()) << "row " << i;
    for (std::size_t c = 0; c < e.series.channels.size(); ++c) {
      ASSERT_TRUE(same_bits(e.series.channels[c], a.series.channels[c])) << "row " << i;
    }
  }
}

class MergeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<std::int64_t> all;
    for (std::int64_t id = 0; id < kCaseCount; ++id) all.push_back(id);
    write_cases(output("whole.h5"), all);
  }
  fs::path output(const std::string& name) const { return scratch_.path() / name; }

 private:
  test::ScratchDir scratch_;
};

TEST_F(MergeTest, ReaderBlocksHoldExactlyTheRowsOfReadResults) {
  const ResultsFile whole = read_results(output("whole.h5"));
  ASSERT_EQ(whole.cases.size(), static_cast<std::size_t>(kCaseCount));
  struct Limits {
    std::size_t rows, samples;
  };
  for (const Limits limits : {Limits{37, 60}, Limits{4096, 65536}, Limits{5000, 10}}) {
    SCOPED_TRACE(std::to_string(limits.rows) + " rows, " + std::to_string(limits.samples) +
                 " samples");
    ResultsReader reader(output("whole.h5"));
    EXPECT_EQ(reader.rows(), whole.cases.size());
    std::vector<CaseRecord> rows;
    std::vector<CaseRecord> block;
    while (const std::size_t count = reader.read(limits.rows, block, limits.samples)) {
      ASSERT_EQ(count, block.size());
      ASSERT_LE(count, limits.rows);
      std::size_t samples = 0;
      for (const CaseRecord& record : block) samples += record.series.samples();
      if (count > 1) {
        EXPECT_LE(samples, limits.samples);  // a row with more comes alone
      }
      for (CaseRecord& record : block) rows.push_back(std::move(record));
    }
    EXPECT_EQ(reader.rows_read(), whole.cases.size());
    expect_same_cases(whole.cases, rows);
  }
}

TEST_F(MergeTest, ManyCasesInShardsMergeToTheUnshardedCases) {
  const ResultsFile whole = read_results(output("whole.h5"));
  // Round-robin over three shards (as --shard K/3), and two contiguous halves.
  std::vector<std::vector<std::int64_t>> round_robin(3), halves(2);
  for (std::int64_t id = 0; id < kCaseCount; ++id) {
    round_robin[static_cast<std::size_t>(id % 3)].push_back(id);
    halves[id < kCaseCount / 2 ? 0 : 1].push_back(id);
  }
  for (const auto& split : {round_robin, halves}) {
    SCOPED_TRACE(std::to_string(split.size()) + " shards");
    std::vector<std::string> shards;
    for (std::size_t k = 0; k < split.size(); ++k) {
      shards.push_back(output("shard" + std::to_string(k) + ".h5").string());
      write_cases(shards.back(), split[k]);
    }
    std::reverse(shards.begin(), shards.end());  // the order given does not matter
    const fs::path merged = output("merged.h5");
    const MergeSummary summary = merge_results(merged, shards);
    EXPECT_EQ(summary.cases, static_cast<std::size_t>(kCaseCount));
    EXPECT_TRUE(summary.missing_case_ids.empty());
    const ResultsFile file = read_results(merged);
    EXPECT_EQ(file.integrity, Integrity::verified);
    EXPECT_EQ(file.header.resolved_json, whole.header.resolved_json);
    ASSERT_EQ(file.header.series_columns.size(), 2U);
    expect_same_cases(whole.cases, file.cases);
    ASSERT_TRUE(file.provenance.has_value());
    EXPECT_EQ(file.provenance->host, split.size() == 3 ? "node-shard0,node-shard1,node-shard2"
                                                       : "node-shard0,node-shard1");
  }
}

TEST_F(MergeTest, OverlappingShardsAreRefusedBeforeAnythingIsWritten) {
  write_cases(output("a.h5"), {0, 1, 2, 5});
  write_cases(output("b.h5"), {3, 5, 8});
  const fs::path merged = output("merged.h5");
  try {
    merge_results(merged, {output("a.h5").string(), output("b.h5").string()});
    FAIL() << "merged shards that share case 5";
  } catch (const MergeError& error) {
    EXPECT_NE(std::string(error.what()).find("case 5 is in more than one shard"),
              std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(merged));
  // Without the overlap: gaps are reported.
  write_cases(output("b.h5"), {3, 8});
  const MergeSummary summary =
      merge_results(merged, {output("a.h5").string(), output("b.h5").string()});
  EXPECT_EQ(summary.cases, 6U);
  EXPECT_EQ(summary.missing_case_ids, (std::vector<std::int64_t>{4, 6, 7}));
}

}  // namespace
}  // namespace roverlab::results
