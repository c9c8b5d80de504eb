// `roverlab merge` streams: merging shards of many cases holds a few blocks of rows, not every
// case of every shard. The peak resident memory of a child `roverlab merge` of two shards of
// 100 000 quasi-static cases each (a single-wheel sweep's columns: 4 parameters, a label, 18
// metrics and a resolved case JSON of half a kilobyte; `roverlab run` writes about 1 kB) stays
// well below the size of the data merged, and the merged file holds every case of both shards,
// in case-id order, unchanged.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "results_schema/results_file.hpp"
#include "tests/support/scratch_dir.hpp"

extern char** environ;

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;
using results::CaseRecord;

// Cases per shard (two shards, ids interleaved as `--shard K/2` deals them).
constexpr std::int64_t kCasesPerShard = 100000;
// Metrics per case (a single-wheel study's count) and length of its resolved JSON [bytes]
// (half a real one: the test stays fast, the data still far larger than a merge's buffers).
constexpr int kMetricCount = 18;
constexpr std::size_t kResolvedJsonBytes = 512;
// Allowed peak resident memory of the merge, as a fraction of the data merged: a merge that held
// every case would need more than the data itself (each case's strings and vectors, and the
// columns they were read from), one that streams needs the program (~30 MB with its libraries)
// plus a few 4096-row blocks and HDF5's small caches (~25 MB). Half the data leaves room for
// the test process's own memory, which Linux counts into the child's peak when the child
// replaces its image (execve), so the figure is an upper bound of the merge's own peak.
constexpr double kAllowedMemoryFractionOfData = 0.5;

results::ResultsHeader quasi_static_header() {
  results::ResultsHeader header;
  header.study_type = "single_wheel";
  header.input_path = "sweep.json";
  header.input_json = "{\"study\": \"single_wheel\"}\n";
  header.resolved_json = R"({"study":"single_wheel","mode":"quasi_static"})";
  header.parameter_columns = {{"slip", "-", "slip ratio"},
                              {"slip_angle_deg", "deg", "slip angle"},
                              {"pass", "-", "pass number"},
                              {"vertical_load_N", "N", "vertical load"}};
  header.label_columns = {{"soil", "", "soil name"}};
  for (int m = 0; m < kMetricCount; ++m) {
    header.metric_columns.push_back({"metric_" + std::to_string(m), "-", "a metric"});
  }
  return header;
}

CaseRecord quasi_static_case(std::int64_t id) {
  CaseRecord record;
  record.case_id = id;
  const double x = static_cast<double>(id);
  record.parameters = {1e-6 * x, 0.0, static_cast<double>(id % 3), 100.0 + 1e-3 * x};
  record.labels = {id % 3 == 0 ? "GRC-1" : "ES-2 lunar regolith simulant"};
  for (int m = 0; m < kMetricCount; ++m) record.metrics.push_back(x * (m + 1) + 0.5);
  record.resolved_case_json =
      R"({"study":"single_wheel","mode":"quasi_static","case":)" + std::to_string(id) +
      R"(,"wheel":{"radius_m":0.125,"width_m":0.12,"grouser_count":)" + std::to_string(id % 24) +
      R"(,"grouser_height_m":0.01},"soil":{"name":"GRC-1","n":1.0,"k_c_N_per_m_n_plus_1":1379.0,)"
      R"("k_phi_N_per_m_n_plus_2":814000.0,"cohesion_Pa":170.0,"friction_angle_deg":31.5,)"
      R"("shear_modulus_m":0.0178},"slip":)" + std::to_string(1e-6 * x) +
      R"(,"vertical_load_N":)" + std::to_string(100.0 + 1e-3 * x) + R"(,"notes":")";
  record.resolved_case_json.resize(kResolvedJsonBytes - 2, 'x');
  record.resolved_case_json += "\"}";
  record.wall_time_s = 1e-4;
  return record;
}

// Bytes of a case's content in memory: its strings and numbers.
std::size_t data_bytes(const CaseRecord& record) {
  std::size_t bytes = record.resolved_case_json.size() + record.message.size() +
                      sizeof(double) * (record.parameters.size() + record.metrics.size() + 2);
  for (const std::string& label : record.labels) bytes += label.size();
  return bytes;
}

// Runs `roverlab merge output shards...` and returns its peak resident memory [bytes]; fails
// the test if it does not exit 0.
long peak_rss_of_merge(const fs::path& output, const std::vector<fs::path>& shards) {
  std::vector<std::string> argv_text = {ROVERLAB_EXE, "merge", output.string()};
  for (const fs::path& shard : shards) argv_text.push_back(shard.string());
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, ROVERLAB_EXE, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  rusage usage{};
  EXPECT_EQ(wait4(pid, &status, 0, &usage), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "roverlab merge failed";
  return usage.ru_maxrss * 1024L;  // ru_maxrss is in KiB on Linux
}

class MergeMemory : public ::testing::Test {
 protected:
  fs::path output(const std::string& name) const { return scratch_.path() / name; }

  // Writes two shards of `cases_per_shard` cases each (even and odd ids), `prefix`0.h5 and
  // `prefix`1.h5; returns the bytes of their cases' content.
  std::size_t write_shards(std::int64_t cases_per_shard, const std::string& prefix) {
    std::size_t bytes = 0;
    for (std::int64_t shard = 0; shard < 2; ++shard) {
      auto writer = results::ResultsWriter::create(
          output(prefix + std::to_string(shard) + ".h5"), quasi_static_header());
      for (std::int64_t i = 0; i < cases_per_shard; ++i) {
        const CaseRecord record = quasi_static_case(2 * i + shard);
        bytes += data_bytes(record);
        writer.append(record);
      }
      writer.close(results::Provenance{});
    }
    return bytes;
  }

 private:
  test::ScratchDir scratch_;
};

TEST_F(MergeMemory, PeakMemoryOfAMergeStaysWellBelowTheDataMerged) {
  const std::size_t data = write_shards(kCasesPerShard, "big_");
  const long peak_bytes =
      peak_rss_of_merge(output("big.h5"), {output("big_0.h5"), output("big_1.h5")});
  rusage self{};
  getrusage(RUSAGE_SELF, &self);
  std::cout << "[merge memory] " << 2 * kCasesPerShard << " cases, " << data / 1000000
            << " MB of case data: peak RSS " << peak_bytes / 1000000
            << " MB (this test process: " << self.ru_maxrss / 1000 << " MB)\n";
  EXPECT_LT(static_cast<double>(peak_bytes),
            kAllowedMemoryFractionOfData * static_cast<double>(data));

  // Every case of both shards, in case-id order, unchanged (read back block by block too).
  results::ResultsReader merged(output("big.h5"));
  EXPECT_EQ(merged.integrity(), results::Integrity::verified);
  ASSERT_EQ(merged.rows(), static_cast<std::size_t>(2 * kCasesPerShard));
  std::vector<CaseRecord> block;
  std::int64_t expected_id = 0;
  while (merged.read(results::ResultsReader::kDefaultBlockRows, block) > 0) {
    for (const CaseRecord& record : block) {
      const CaseRecord expected = quasi_static_case(expected_id++);
      ASSERT_EQ(record.case_id, expected.case_id);
      ASSERT_EQ(record.resolved_case_json, expected.resolved_case_json);
      ASSERT_EQ(record.labels, expected.labels);
      ASSERT_EQ(record.parameters, expected.parameters);
      ASSERT_EQ(record.metrics, expected.metrics);
    }
  }
  EXPECT_EQ(expected_id, 2 * kCasesPerShard);
}

}  // namespace
}  // namespace roverlab::app
