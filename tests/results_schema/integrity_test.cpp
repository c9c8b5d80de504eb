// Tests of the integrity block of results files (schema version 3): its format (cross-checked
// with zlib's CRC-32 over the raw bytes), what counts as verified, unsealed and unverified, and a
// fuzz test: single-byte changes anywhere in a small results file are reported as corruption
// naming the file by read_results and by merge_results — never a crash (each read runs in a
// child process, so a crash shows as a signal), never a merged file.
#include "results_schema/integrity.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "results_schema/merge.hpp"
#include "results_schema/results_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::results {
namespace {

namespace fs = std::filesystem;

// Single-byte changes the fuzz test makes, and the seed that picks them (fixed: reproducible).
constexpr int kFuzzFlips = 200;
constexpr std::uint64_t kFuzzSeed = 20261218;
// Of those, the first ones land in the integrity block (a few percent of a small file, which
// uniform offsets alone might miss), the others anywhere in the file.
constexpr int kFuzzFlipsInBlock = 20;

// --- files --------------------------------------------------------------------------------

ResultsHeader small_header() {
  ResultsHeader header;
  header.study_type = "slope_climb";
  header.input_path = "study.json";
  header.input_json = "{\"study\": \"slope_climb\"}\n";
  header.resolved_json = R"({"study":"slope_climb","slope_deg":10})";
  header.parameter_columns = {{"slip", "-", "slip ratio"}};
  header.label_columns = {{"soil", "", "soil name"}};
  header.metric_columns = {{"drawbar_pull_N", "N", "drawbar pull"},
                           {"sinkage_m", "m", "sinkage"}};
  header.series_columns = {{"mean_slip", "-", "mean slip"}, {"com_x_m", "m", "centre of mass x"}};
  return header;
}

// Case `id`: ok with a few samples, or (every third case) failed without series.
CaseRecord small_case(std::int64_t id) {
  CaseRecord record;
  record.case_id = id;
  const double x = static_cast<double>(id);
  record.parameters = {0.05 * x};
  record.labels = {id % 2 == 0 ? "GRC-1" : "SSC-1"};
  record.resolved_case_json = "{\"case\":" + std::to_string(id) + "}";
  record.wall_time_s = 0.01 * x;
  if (id % 3 == 2) {
    record.status = CaseStatus::failed_no_equilibrium;
    record.message = "no equilibrium";
    record.metrics = {std::nan(""), std::nan("")};
    return record;
  }
  record.metrics = {10.0 + x, 0.001 * x};
  record.series.channels.assign(2, {});
  for (int k = 0; k < 5 + id; ++k) {
    record.series.time_s.push_back(0.1 * k);
    record.series.channels[0].push_back(0.01 * k * x);
    record.series.channels[1].push_back(0.2 * k);
  }
  return record;
}

Provenance small_provenance() {
  Provenance provenance;
  provenance.version = "0.1.0";
  provenance.git_revision = "unknown";
  provenance.host = "test-host";
  provenance.started_utc = "2026-01-01T00:00:00Z";
  provenance.finished_utc = "2026-01-01T00:00:01Z";
  return provenance;
}

// Writes the cases with ids in `ids` and closes (seals) the file.
void write_small_file(const fs::path& path, const std::vector<std::int64_t>& ids) {
  ResultsWriter writer = ResultsWriter::create(path, small_header());
  for (const std::int64_t id : ids) writer.append(small_case(id));
  writer.close(small_provenance());
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// What the code under test did in the child process.
enum ChildOutcome : int {
  kChildSucceeded = 10,
  kChildReportedCorruption = 11,  // CorruptResultsError naming the file and saying "corrupt"
  kChildBadCorruptionMessage = 12,
  kChildOtherError = 13,
};

// Runs `body` in a forked child and returns its wait status. The child reports how `body`
// ended in its exit code; a crash inside HDF5 shows as WIFSIGNALED.
int wait_status_of_child(const std::function<void()>& body, const std::string& expected_file) {
  const pid_t pid = fork();
  if (pid == 0) {
    int code = kChildSucceeded;
    try {
      body();
    } catch (const CorruptResultsError& error) {
      const std::string message = error.what();
      code = message.find(expected_file) != std::string::npos &&
                     message.find("corrupt") != std::string::npos
                 ? kChildReportedCorruption
                 : kChildBadCorruptionMessage;
    } catch (...) {
      code = kChildOtherError;
    }
    _exit(code);  // no gtest or static teardown in the child
  }
  int status = 0;
  EXPECT_GT(pid, 0) << "fork failed";
  if (pid > 0) {
    EXPECT_EQ(waitpid(pid, &status, 0), pid);
  }
  return status;
}

class IntegrityTest : public ::testing::Test {
 protected:
  fs::path output(const std::string& name) const { return scratch_.path() / name; }

 private:
  test::ScratchDir scratch_;
};

// --- format -------------------------------------------------------------------------------

TEST_F(IntegrityTest, ClosedFileStartsWithABlockHoldingItsLengthAndCrc32) {
  const fs::path path = output("sealed.h5");
  write_small_file(path, {0, 1, 2, 3});
  const std::string bytes = read_bytes(path);
  ASSERT_GT(bytes.size(), kIntegrityBlockBytes);
  const std::string rest = bytes.substr(kIntegrityBlockBytes);
  const auto crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(rest.data()), static_cast<uInt>(rest.size())));
  char crc_text[9];
  std::snprintf(crc_text, sizeof crc_text, "%08x", static_cast<unsigned>(crc));
  std::string expected = "roverlab.results integrity 1\nbytes " + std::to_string(bytes.size()) +
                         "\ncrc32 " + crc_text + "\n";
  expected.resize(kIntegrityBlockBytes, '\0');
  EXPECT_EQ(bytes.substr(0, kIntegrityBlockBytes), expected);
  EXPECT_EQ(rest.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));  // the HDF5 superblock

  EXPECT_EQ(check_results_file(path), Integrity::verified);
  const ResultsFile file = read_results(path);
  EXPECT_EQ(file.integrity, Integrity::verified);
  EXPECT_EQ(file.schema_version, kSchemaVersion);
  ASSERT_EQ(file.cases.size(), 4U);
  EXPECT_EQ(file.cases[3].series.samples(), 8U);
  // Plain HDF5 (h5py, h5dump) opens it too: the block is an ordinary HDF5 user block.
  const hid_t raw = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(raw, 0);
  H5Fclose(raw);
}

TEST_F(IntegrityTest, EditedInPlaceFileIsCorruptUntilSealedAgain) {
  const fs::path path = output("edited.h5");
  write_small_file(path, {0, 1, 2});
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t dataset = H5Dopen2(file, "/cases/metrics/drawbar_pull_N", H5P_DEFAULT);
    ASSERT_GE(dataset, 0);
    const std::vector<double> altered = {1.0, 2.0, 3.0};
    EXPECT_GE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, altered.data()),
              0);
    H5Dclose(dataset);
    H5Fclose(file);
  }
  EXPECT_THROW(read_results(path), CorruptResultsError);
  seal_results_file(path);
  const ResultsFile file = read_results(path);
  EXPECT_EQ(file.integrity, Integrity::verified);
  ASSERT_EQ(file.cases.size(), 3U);
  EXPECT_EQ(file.cases[2].metrics[0], 3.0);
}

TEST_F(IntegrityTest, TruncatedOrExtendedFileIsCorrupt) {
  const fs::path path = output("whole.h5");
  write_small_file(path, {0, 1});
  const std::string bytes = read_bytes(path);
  for (const std::string& changed : {bytes.substr(0, bytes.size() - 1), bytes + '\0',
                                     bytes.substr(0, kIntegrityBlockBytes + 8),
                                     bytes.substr(0, 100)}) {
    SCOPED_TRACE(changed.size());
    const fs::path copy = output("changed.h5");
    write_bytes(copy, changed);
    EXPECT_THROW(check_results_file(copy), CorruptResultsError);
    EXPECT_THROW(read_results(copy), CorruptResultsError);
  }
}

TEST_F(IntegrityTest, UnclosedFileIsUnsealedAndADamagedEmptyBlockIsCorrupt) {
  const fs::path path = output("open.h5");
  const fs::path snapshot = output("snapshot.h5");
  ResultsWriter writer = ResultsWriter::create(path, small_header());
  writer.append(small_case(0));
  writer.flush();
  fs::copy_file(path, snapshot);
  writer.close(small_provenance());
  EXPECT_EQ(read_results(snapshot).integrity, Integrity::unsealed);
  EXPECT_EQ(read_results(path).integrity, Integrity::verified);

  std::string bytes = read_bytes(snapshot);
  bytes[100] = 'x';
  write_bytes(snapshot, bytes);
  EXPECT_THROW(read_results(snapshot), CorruptResultsError);
}

TEST_F(IntegrityTest, OldVersionsReadUnverifiedAndVersion3WithoutABlockIsCorrupt) {
  const fs::path old = fs::path(ROVERLAB_SOURCE_DIR) / "tests/data/results/v1_default_study.h5";
  EXPECT_EQ(check_results_file(old), Integrity::unverified);
  EXPECT_EQ(read_results(old).integrity, Integrity::unverified);

  // The same file claiming schema version 3 lacks the block every version 3 file has.
  const fs::path claimed = output("claims_v3.h5");
  fs::copy_file(old, claimed);
  {
    const hid_t file = H5Fopen(claimed.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    ASSERT_GE(H5Adelete_by_name(file, "/", "schema_version", H5P_DEFAULT), 0);
    write_int32_attribute(file, "schema_version", kSchemaVersion, "test");
    H5Fclose(file);
  }
  try {
    read_results(claimed);
    FAIL() << "read a version 3 file without an integrity block";
  } catch (const CorruptResultsError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(claimed.string()), std::string::npos) << message;
    EXPECT_NE(message.find("no integrity block"), std::string::npos) << message;
  }
  // Sealing needs the user block: a file without one is left alone.
  const std::string before = read_bytes(claimed);
  EXPECT_THROW(seal_results_file(claimed), Hdf5Error);
  EXPECT_EQ(read_bytes(claimed), before);
}

TEST_F(IntegrityTest, MergeJoinsOnlyVerifiedShards) {
  const fs::path even = output("even.h5");
  write_small_file(even, {0, 2});
  const fs::path old = fs::path(ROVERLAB_SOURCE_DIR) / "tests/data/results/v1_default_study.h5";
  const fs::path unsealed = output("unsealed.h5");
  {
    ResultsWriter writer = ResultsWriter::create(output("open.h5"), small_header());
    writer.append(small_case(1));
    writer.flush();
    fs::copy_file(output("open.h5"), unsealed);
    writer.close(small_provenance());
  }
  for (const fs::path& shard : {old, unsealed}) {
    SCOPED_TRACE(shard);
    const fs::path merged = output("merged.h5");
    try {
      merge_results(merged, {even.string(), shard.string()});
      FAIL() << "merged a shard without a verified integrity block";
    } catch (const MergeError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(shard.string()), std::string::npos) << message;
      EXPECT_NE(message.find("no integrity block"), std::string::npos) << message;
    }
    EXPECT_FALSE(fs::exists(merged));
  }
}

// --- fuzz ---------------------------------------------------------------------------------

// Every single-byte change of a small results file (200 of them, at seeded random offsets, each
// XORed with a random non-zero byte) is reported as corruption naming the file, by read_results
// and by merge_results, and the merge writes nothing. The CRC covers every byte after the
// block and the block must be exactly what the writer wrote, so no byte goes unchecked (there
// is no "byte that does not matter" to allow for).
TEST_F(IntegrityTest, SingleByteChangesAreReportedAsCorruptionNeverACrash) {
  const fs::path original = output("original.h5");
  const fs::path other_shard = output("other_shard.h5");
  write_small_file(original, {0, 2, 3, 5, 6});
  write_small_file(other_shard, {1, 4});
  const std::string bytes = read_bytes(original);
  ASSERT_GT(bytes.size(), kIntegrityBlockBytes);

  std::mt19937_64 random(kFuzzSeed);
  std::uniform_int_distribution<int> mask_of(1, 255);
  const fs::path damaged = output("damaged.h5");
  const fs::path merged = output("merged.h5");
  for (int flip = 0; flip < kFuzzFlips; ++flip) {
    const std::size_t last = flip < kFuzzFlipsInBlock ? kIntegrityBlockBytes - 1 : bytes.size() - 1;
    const std::size_t offset = std::uniform_int_distribution<std::size_t>(0, last)(random);
    const auto mask = static_cast<char>(mask_of(random));
    SCOPED_TRACE("byte " + std::to_string(offset) + " of " + std::to_string(bytes.size()));
    std::string changed = bytes;
    changed[offset] = static_cast<char>(changed[offset] ^ mask);
    write_bytes(damaged, changed);

    const int read_status =
        wait_status_of_child([&] { (void)read_results(damaged); }, damaged.string());
    ASSERT_FALSE(WIFSIGNALED(read_status))
        << "read_results crashed with signal " << WTERMSIG(read_status);
    ASSERT_TRUE(WIFEXITED(read_status));
    EXPECT_EQ(WEXITSTATUS(read_status), kChildReportedCorruption);

    const int merge_status = wait_status_of_child(
        [&] { (void)merge_results(merged, {other_shard.string(), damaged.string()}); },
        damaged.string());
    ASSERT_FALSE(WIFSIGNALED(merge_status))
        << "merge_results crashed with signal " << WTERMSIG(merge_status);
    ASSERT_TRUE(WIFEXITED(merge_status));
    EXPECT_EQ(WEXITSTATUS(merge_status), kChildReportedCorruption);
    EXPECT_FALSE(fs::exists(merged)) << "a corrupt shard was merged";
  }
}

}  // namespace
}  // namespace roverlab::results
