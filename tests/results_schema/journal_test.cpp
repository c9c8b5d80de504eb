// Tests of the case journal (results_schema/journal.hpp): exact round trips of metrics and
// series (hexadecimal doubles), series read back by line offset, torn last lines skipped (and
// cut off on resume), edited or damaged lines refused by their checksum naming the journal and
// the line, version 1 and 2 journals (no checksums) still read and appended to in their own
// format, and write failures that name the path and the system's reason (a full disk:
// /dev/full).
#include "results_schema/journal.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace roverlab::results {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = fs::path(ROVERLAB_BINARY_DIR) / "test_output" / "journal" /
                 (std::string(info->test_suite_name()) + "." + info->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  fs::path output(const std::string& name) const { return directory_ / name; }

 private:
  fs::path directory_;
};

void expect_same_doubles(const std::vector<double>& expected, const std::vector<double>& actual,
                         const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(expected[i]), std::bit_cast<std::uint64_t>(actual[i]))
        << what << "[" << i << "]: expected " << expected[i] << ", got " << actual[i];
  }
}

void expect_same_series(const CaseSeries& expected, const CaseSeries& actual) {
  expect_same_doubles(expected.time_s, actual.time_s, "time_s");
  ASSERT_EQ(expected.empty() ? 0 : expected.channels.size(), actual.channels.size());
  for (std::size_t c = 0; c < actual.channels.size(); ++c) {
    expect_same_doubles(expected.channels[c], actual.channels[c], "channel " + std::to_string(c));
  }
}

// Awkward values on purpose: NaN, infinities, -0.0, subnormal, the largest double, 0.1.
std::vector<JournalRecord> sample_records() {
  JournalRecord with_series;
  with_series.case_id = 3;
  with_series.wall_time_s = 0.125;
  with_series.metrics = {0.1, kNaN, -kInf};
  with_series.series.time_s = {0.0, 0.002, 0.004};
  with_series.series.channels = {{-0.0, 1e-310, std::numeric_limits<double>::max()},
                                 {kNaN, kInf, -3.25},
                                 {1.0 / 3.0, 2.0 / 3.0, 1.0}};
  with_series.message = "";
  JournalRecord failed;
  failed.case_id = 1;
  failed.status = CaseStatus::failed_nonfinite;
  failed.metrics = {kNaN, kNaN, kNaN};
  failed.message = "non-finite state \"chassis\"\nat t = 0.5 s\t(café)";
  JournalRecord recorded_empty;  // series on, no samples
  recorded_empty.case_id = 4;
  recorded_empty.metrics = {1.0, 2.0, 3.0};
  recorded_empty.series.channels.assign(3, {});
  return {with_series, failed, recorded_empty};
}

TEST_F(JournalTest, MetricsAndSeriesRoundTripExactly) {
  const fs::path path = output("case.journal");
  const std::vector<JournalRecord> records = sample_records();
  std::vector<std::uint64_t> offsets;
  {
    JournalWriter writer(path, "0123456789abcdef", false);
    EXPECT_EQ(writer.version(), kJournalVersion);
    for (const JournalRecord& r : records) offsets.push_back(writer.append(r));
  }
  const JournalContents loaded = read_journal(path, JournalSeries::load);
  EXPECT_EQ(loaded.fingerprint, "0123456789abcdef");
  EXPECT_EQ(loaded.version, kJournalVersion);
  EXPECT_EQ(loaded.skipped_lines, 0);
  ASSERT_EQ(loaded.records.size(), 3U);
  // Sorted by case id: 1 (failed), 3 (series), 4 (no samples).
  const JournalRecord* by_id[] = {&records[1], &records[0], &records[2]};
  const std::uint64_t offset_by_id[] = {offsets[1], offsets[0], offsets[2]};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const JournalRecord& expected = *by_id[i];
    const JournalRecord& actual = loaded.records[i];
    EXPECT_EQ(actual.case_id, expected.case_id);
    EXPECT_EQ(actual.status, expected.status);
    EXPECT_EQ(actual.message, expected.message);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(actual.wall_time_s),
              std::bit_cast<std::uint64_t>(expected.wall_time_s));
    expect_same_doubles(expected.metrics, actual.metrics, "metrics");
    expect_same_series(expected.series, actual.series);
    EXPECT_EQ(actual.series_samples, expected.series.samples());
    EXPECT_EQ(actual.line_offset, offset_by_id[i]);
  }

  // Without loading: lengths and offsets only; the reader finds each series by its offset.
  const JournalContents skipped = read_journal(path);
  JournalSeriesReader reader(path);
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_TRUE(skipped.records[i].series.time_s.empty());
    EXPECT_EQ(skipped.records[i].series_samples, by_id[i]->series.samples());
    expect_same_series(by_id[i]->series,
                       reader.read(skipped.records[i].line_offset, skipped.records[i].case_id));
  }
  // A wrong offset or case id is an error, not another case's series.
  EXPECT_THROW((void)reader.read(skipped.records[1].line_offset, 99), std::runtime_error);
  EXPECT_THROW((void)reader.read(skipped.records[1].line_offset + 1, 3), std::runtime_error);
}

TEST_F(JournalTest, TornLastLineIsSkippedAndAppendingContinuesOnANewLine) {
  const fs::path path = output("torn.journal");
  const std::vector<JournalRecord> records = sample_records();
  {
    JournalWriter writer(path, "f", false);
    writer.append(records[2]);
    writer.append(records[0]);  // the one with series, last
  }
  // A kill in the middle of the last line: cut it inside its series values.
  const auto full = fs::file_size(path);
  fs::resize_file(path, full - 12);
  JournalContents contents = read_journal(path, JournalSeries::load);
  EXPECT_EQ(contents.skipped_lines, 1);
  ASSERT_EQ(contents.records.size(), 1U);
  EXPECT_EQ(contents.records[0].case_id, 4);

  // --resume cuts the torn line off and appends after the last complete one; the old and the
  // new record read back, and every line is whole.
  std::uint64_t offset = 0;
  {
    JournalWriter writer(path, "f", true);
    offset = writer.append(records[0]);
  }
  contents = read_journal(path, JournalSeries::load);
  EXPECT_EQ(contents.skipped_lines, 0);
  ASSERT_EQ(contents.records.size(), 2U);
  EXPECT_EQ(contents.records[0].case_id, 3);
  EXPECT_EQ(contents.records[0].line_offset, offset);
  expect_same_series(records[0].series, contents.records[0].series);
  EXPECT_EQ(contents.records[1].case_id, 4);
}

TEST_F(JournalTest, Version1JournalIsReadAndAppendedInItsOwnFormat) {
  // A journal of the version 1 writer (no series fields): header, two records.
  const fs::path path = output("v1.journal");
  std::ofstream(path, std::ios::binary)
      << "roverlab-journal 1 00ff00ff00ff00ff\n"
      << "C 0 0 1p-3 2 1.8p+1 -1p+0 \"\"\n"
      << "C 1 2 1p-2 2 nan nan \"non-finite state\"\n";
  JournalContents contents = read_journal(path, JournalSeries::load);
  EXPECT_EQ(contents.version, 1);
  ASSERT_EQ(contents.records.size(), 2U);
  EXPECT_EQ(contents.records[0].metrics, (std::vector<double>{3.0, -1.0}));
  EXPECT_EQ(contents.records[1].status, CaseStatus::failed_nonfinite);
  EXPECT_EQ(contents.records[1].message, "non-finite state");
  EXPECT_TRUE(contents.records[0].series.empty());

  // Resuming it appends version 1 lines, which read back; a series cannot go into it.
  JournalWriter writer(path, "00ff00ff00ff00ff", true);
  EXPECT_EQ(writer.version(), 1);
  JournalRecord plain;
  plain.case_id = 2;
  plain.metrics = {0.5, 0.25};
  writer.append(plain);
  JournalRecord with_series = sample_records()[0];
  try {
    writer.append(with_series);
    FAIL() << "a series went into a version 1 journal";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("version 1"), std::string::npos) << error.what();
  }
  contents = read_journal(path);
  EXPECT_EQ(contents.skipped_lines, 0);
  ASSERT_EQ(contents.records.size(), 3U);
  EXPECT_EQ(contents.records[2].metrics, (std::vector<double>{0.5, 0.25}));
}

TEST_F(JournalTest, UnknownVersionOrForeignFileIsRejectedNamingIt) {
  const fs::path future = output("future.journal");
  const std::string future_version = std::to_string(kJournalVersion + 1);
  std::ofstream(future) << "roverlab-journal " << future_version
                        << " abc\nC 0 0 0p+0 0 0 0 \"\"\n";
  try {
    (void)read_journal(future);
    FAIL() << "read a version " << future_version << " journal";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("version " + future_version), std::string::npos) << message;
    EXPECT_NE(message.find(future.string()), std::string::npos) << message;
  }
  const fs::path foreign = output("foreign.journal");
  std::ofstream(foreign) << "slip,drawbar_pull_N\n0.1,3\n";
  EXPECT_THROW((void)read_journal(foreign), std::runtime_error);
  EXPECT_THROW(JournalWriter(foreign, "abc", true), std::runtime_error);
}

std::vector<std::string> read_lines(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void write_lines(const fs::path& path, const std::vector<std::string>& lines, bool last_newline) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    out << lines[i];
    if (i + 1 < lines.size() || last_newline) out << '\n';
  }
}

// Expects read_journal to refuse `path` as corrupt at `line`, naming the journal, the line and
// the way out.
void expect_corrupt_at(const fs::path& path, std::uint64_t line) {
  try {
    (void)read_journal(path);
    FAIL() << "read an edited journal";
  } catch (const JournalCorruptError& error) {
    const std::string message = error.what();
    EXPECT_EQ(error.line(), line);
    EXPECT_EQ(error.path(), path);
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("line " + std::to_string(line)), std::string::npos) << message;
    EXPECT_NE(message.find("corrupt"), std::string::npos) << message;
    EXPECT_NE(message.find("delete the journal to start over"), std::string::npos) << message;
  }
}

// A line changed into another well-formed record (a metric edited, the case id edited, even the
// whole line replaced by a line of another journal with the same content) is refused; so is an
// edited header. Only the torn last line (no '\n') is skipped, as after a kill.
TEST_F(JournalTest, EditedLineIsRefusedNamingTheJournalAndTheLine) {
  const fs::path path = output("edited.journal");
  {
    JournalWriter writer(path, "0123456789abcdef", false);
    for (const JournalRecord& r : sample_records()) writer.append(r);
  }
  const std::vector<std::string> lines = read_lines(path);
  ASSERT_EQ(lines.size(), 4U);  // header and three records
  ASSERT_EQ(read_journal(path).records.size(), 3U);
  const fs::path edited = output("edited_copy.journal");

  // Line 4 (case 4): metric 1.0 ("1p+0") becomes 2.0; the line still parses.
  std::vector<std::string> changed = lines;
  const std::size_t at = changed[3].find(" 1p+0 ");
  ASSERT_NE(at, std::string::npos) << changed[3];
  changed[3].replace(at, 6, " 1p+1 ");
  write_lines(edited, changed, true);
  expect_corrupt_at(edited, 4);

  // Line 2: the case id 3 becomes 5.
  changed = lines;
  ASSERT_EQ(changed[1].rfind("C 3 ", 0), 0U) << changed[1];
  changed[1][2] = '5';
  write_lines(edited, changed, true);
  expect_corrupt_at(edited, 2);

  // The checksum alone edited, or dropped (a version 2 line in a version 3 journal).
  changed = lines;
  changed[2].back() = changed[2].back() == '0' ? '1' : '0';
  write_lines(edited, changed, true);
  expect_corrupt_at(edited, 3);
  changed = lines;
  changed[2].resize(changed[2].rfind(' '));
  write_lines(edited, changed, true);
  expect_corrupt_at(edited, 3);

  // The header's fingerprint edited.
  changed = lines;
  changed[0][changed[0].find("0123")] = 'f';
  write_lines(edited, changed, true);
  expect_corrupt_at(edited, 1);

  // The same edit on a last line without its '\n' is a torn line: skipped silently.
  changed = lines;
  changed[3].replace(at, 6, " 1p+1 ");
  write_lines(edited, changed, false);
  const JournalContents torn = read_journal(edited);
  EXPECT_EQ(torn.skipped_lines, 1);
  EXPECT_EQ(torn.records.size(), 2U);
}

// A version 2 journal (an older roverlab: no checksums) is read as it always was, a line that
// does not parse skipped, and appended to with version 2 lines.
TEST_F(JournalTest, Version2JournalIsReadUncheckedAndAppendedInItsOwnFormat) {
  const fs::path path = output("v2.journal");
  std::ofstream(path, std::ios::binary)
      << "roverlab-journal 2 00ff00ff00ff00ff\n"
      << "C 0 0 1p-3 2 1.8p+1 -1p+0 2 1 0p+0 1p-1 1p+0 1p+1 \"\"\n"
      << "not a record\n"
      << "C 1 2 1p-2 2 nan nan 0 0 \"non-finite state\"\n";
  JournalContents contents = read_journal(path, JournalSeries::load);
  EXPECT_EQ(contents.version, 2);
  EXPECT_EQ(contents.skipped_lines, 1);
  ASSERT_EQ(contents.records.size(), 2U);
  EXPECT_EQ(contents.records[0].series.channels, (std::vector<std::vector<double>>{{1.0, 2.0}}));
  {
    JournalWriter writer(path, "00ff00ff00ff00ff", true);
    EXPECT_EQ(writer.version(), 2);
    JournalRecord plain;
    plain.case_id = 2;
    plain.metrics = {0.5, 0.25};
    writer.append(plain);
  }
  EXPECT_EQ(read_lines(path).back(), "C 2 0 0p+0 2 1p-1 1p-2 0 0 \"\"");
  EXPECT_EQ(read_journal(path).records.size(), 3U);
}

// A full disk (/dev/full: every write fails with ENOSPC): the error names the journal and the
// reason, and the new journal without its header is not left behind (it would block the next
// run); the device itself is never touched.
TEST_F(JournalTest, WriteToAFullDiskNamesThePathAndTheReason) {
  ASSERT_TRUE(fs::exists("/dev/full"));
  const fs::path path = output("full.journal");
  fs::create_symlink("/dev/full", path);
  try {
    JournalWriter writer(path, "abc", false);
    FAIL() << "wrote a journal header to /dev/full";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(path)));
  EXPECT_TRUE(fs::exists("/dev/full"));
}

}  // namespace
}  // namespace roverlab::results
