// The roverlab binary on hostile command lines and files (each a class of input, not just one
// example): an output that is the study file or the other output, a directory as the study
// file, the advice on a left-over journal, an output directory that cannot be written, bounds
// of --max-cases and --checkpoint-seconds, --set values JSON cannot hold, and NUL bytes in the
// study file. Each must be refused before any case runs, with exit 2 (bad input) or 3 (I/O),
// and the same answer from `check` as from `run`; and a CSV summary that fails after the run
// must say that the results file is complete.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/run_command.hpp"
#include "results_schema/journal.hpp"
#include "results_schema/results_file.hpp"
#include "studies/study.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

struct Ran {
  int exit_code = -1;
  std::string err;
};

// Runs the binary with `args`; stdout to /dev/null, stderr kept.
Ran roverlab(const test::ScratchDir& scratch, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {ROVERLAB_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  test::ChildOptions options;
  options.stderr_path = scratch.path() / "stderr.txt";
  const int status = test::wait_child(test::spawn_child(argv, options));
  Ran ran;
  if (WIFEXITED(status)) ran.exit_code = WEXITSTATUS(status);
  ran.err = test::read_file_text(options.stderr_path);
  return ran;
}

// The Table 4 single-wheel example (7 quick cases).
std::string table4_text() {
  return studies::read_study_file(fs::path(ROVERLAB_SOURCE_DIR) /
                                  "studies/examples/single_wheel_table4.json")
      .text;
}

// That study as a file in the scratch directory.
fs::path write_study(const test::ScratchDir& scratch, const std::string& name = "s.json") {
  const fs::path path = scratch.path() / name;
  std::ofstream(path, std::ios::binary) << table4_text();
  return path;
}

std::string text_of(const fs::path& path) { return test::read_file_text(path); }

// No case ran: nothing was written next to the outputs.
void expect_nothing_written(const fs::path& h5) {
  EXPECT_FALSE(fs::exists(h5.string() + ".journal")) << h5;
  EXPECT_FALSE(fs::exists(h5.string() + ".tmp")) << h5;
}

TEST(RunHardening, AnOutputThatIsTheStudyFileOrTheOtherOutputIsRefused) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const std::string original = text_of(study);
  const std::string d = scratch.path().string() + "/";
  fs::create_symlink(study, d + "alias.json");
  const std::vector<std::vector<std::string>> commands = {
      {"run", study.string(), "-o", study.string()},              // -o the study file
      {"run", study.string(), "-o", d + "alias.json"},            // through a symbolic link
      {"run", study.string(), "-o", d + "r.h5", "--csv", study.string()},  // --csv the study
      {"run", study.string(), "-o", d + "r.h5", "--csv", d + "r.h5"},      // -o = --csv
      {"run", study.string(), "-o", d + "r.h5", "--csv", d + "r.h5.journal"},
      {"run", study.string(), "-o", d + "r.h5", "--csv", d + "./r.h5.tmp"}};
  for (const auto& command : commands) {
    SCOPED_TRACE(command.back());
    const Ran ran = roverlab(scratch, command);
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
    EXPECT_NE(ran.err.find("are the same file"), std::string::npos) << ran.err;
    EXPECT_EQ(text_of(study), original);
    EXPECT_FALSE(fs::exists(d + "r.h5"));
    expect_nothing_written(d + "r.h5");
    expect_nothing_written(study);
  }
}

// The same class in `merge`: the merged file may not be one of the shards.
TEST(RunHardening, AMergedFileThatIsAShardIsRefused) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const std::string d = scratch.path().string() + "/";
  for (const char* k : {"1", "2"}) {
    const Ran ran = roverlab(scratch, {"run", study.string(), "-o", d + "p" + k + ".h5", "--shard",
                                       std::string(k) + "/2", "--quiet"});
    ASSERT_EQ(ran.exit_code, kExitOk) << ran.err;
  }
  const std::string before = text_of(d + "p1.h5");
  fs::create_hard_link(d + "p2.h5", d + "p2_link.h5");
  for (const std::string& merged : {d + "p1.h5", d + "./p1.h5", d + "p2_link.h5"}) {
    SCOPED_TRACE(merged);
    const Ran ran = roverlab(scratch, {"merge", merged, d + "p1.h5", d + "p2.h5"});
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
    EXPECT_NE(ran.err.find("are the same file"), std::string::npos) << ran.err;
  }
  EXPECT_EQ(text_of(d + "p1.h5"), before);
  EXPECT_EQ(roverlab(scratch, {"merge", d + "all.h5", d + "p1.h5", d + "p2.h5"}).exit_code, kExitOk);
}

TEST(RunHardening, ADirectoryAsTheStudyFileIsNamedSo) {
  const test::ScratchDir scratch;
  const fs::path dir = scratch.path() / "a_folder.json";
  fs::create_directories(dir);
  for (const std::vector<std::string>& command :
       {std::vector<std::string>{"check", dir.string()},
        std::vector<std::string>{"run", dir.string(), "-o", (scratch.path() / "r.h5").string()}}) {
    const Ran ran = roverlab(scratch, command);
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
    EXPECT_NE(ran.err.find(dir.string() + ": (document): expected a readable JSON study file, "
                           "found a directory"),
              std::string::npos)
        << ran.err;
    EXPECT_EQ(ran.err.find("syntax error"), std::string::npos) << ran.err;
  }
}

// A left-over journal: one instruction (continue with --resume, or delete it to start over),
// the same whether --resume was missing or the journal is another study's; never "run without
// --resume" (which would be refused again), never "interrupted" (the run may still be going).
TEST(RunHardening, JournalAdviceIsOneConsistentInstruction) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  const fs::path journal = h5.string() + ".journal";
  { results::JournalWriter writer(journal, results::fingerprint_of("another study"), false); }
  const std::string before = text_of(journal);
  for (const bool resume : {false, true}) {
    SCOPED_TRACE(resume);
    std::vector<std::string> command = {"run", study.string(), "-o", h5.string(), "--quiet"};
    if (resume) command.push_back("--resume");
    const Ran ran = roverlab(scratch, command);
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
    EXPECT_NE(ran.err.find("to start over, delete " + journal.string()), std::string::npos)
        << ran.err;
    EXPECT_EQ(ran.err.find("without --resume"), std::string::npos) << ran.err;
    EXPECT_EQ(ran.err.find("interrupted"), std::string::npos) << ran.err;
    if (!resume) {
      EXPECT_NE(ran.err.find("run the same command with --resume"), std::string::npos) << ran.err;
    }
    EXPECT_FALSE(fs::exists(h5));
    EXPECT_EQ(text_of(journal), before);
  }
}

TEST(RunHardening, AnUnwritableOutputIsFoundBeforeTheFirstCase) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  const fs::path missing = scratch.path() / "missing";
  { std::ofstream(scratch.path() / "plain") << "x"; }
  const std::vector<std::vector<std::string>> commands = {
      {"run", study.string(), "-o", h5.string(), "--csv", (missing / "r.csv").string()},
      {"run", study.string(), "-o", h5.string(), "--csv", scratch.path().string()},
      {"run", study.string(), "-o", (missing / "r.h5").string()},
      {"run", study.string(), "-o", (scratch.path() / "plain" / "r.h5").string()}};
  for (const auto& command : commands) {
    SCOPED_TRACE(command.back());
    const Ran ran = roverlab(scratch, command);
    EXPECT_EQ(ran.exit_code, kExitInternal) << ran.err;
    EXPECT_NE(ran.err.find("roverlab: cannot write results: "), std::string::npos) << ran.err;
    // Nothing ran, so nothing is "at its last checkpoint".
    EXPECT_EQ(ran.err.find("checkpoint"), std::string::npos) << ran.err;
    EXPECT_FALSE(fs::exists(h5));
    expect_nothing_written(h5);
  }
}

// The CSV summary failing after every case ran (its temporary on a full device): exit 3, and
// the message says what holds: OUT.h5 is this run's complete file (not "at an old checkpoint"),
// and --resume writes the summary without running a case again.
TEST(RunHardening, ACsvThatFailsAfterTheRunLeavesACompleteResultsFileAndSaysSo) {
  ASSERT_TRUE(fs::exists("/dev/full"));
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  const fs::path csv = scratch.path() / "r.csv";
  fs::create_symlink("/dev/full", csv.string() + ".tmp");
  const std::vector<std::string> command = {"run", study.string(), "-o", h5.string(), "--csv",
                                            csv.string(), "--quiet"};
  const Ran ran = roverlab(scratch, command);
  EXPECT_EQ(ran.exit_code, kExitInternal) << ran.err;
  EXPECT_NE(ran.err.find("roverlab: cannot write results: "), std::string::npos) << ran.err;
  EXPECT_EQ(ran.err.find("checkpoint"), std::string::npos) << ran.err;
  EXPECT_NE(ran.err.find(h5.string() + " holds every finished case of this run; the CSV summary "
                         "was not written"),
            std::string::npos)
      << ran.err;
  EXPECT_EQ(results::read_results(h5).cases.size(), 7U);
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_FALSE(fs::exists(fs::symlink_status(csv.string() + ".tmp")));  // only the link went
  std::vector<std::string> resume = command;
  resume.push_back("--resume");
  const Ran resumed = roverlab(scratch, resume);
  EXPECT_EQ(resumed.exit_code, kExitOk) << resumed.err;
  EXPECT_TRUE(fs::exists(csv));
  EXPECT_FALSE(fs::exists(h5.string() + ".journal"));
}

TEST(RunHardening, MaxCasesAndCheckpointSecondsAreValidatedWithAShortMessage) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  // A one-line message, not a bound of hundreds of digits.
  constexpr std::size_t kShortMessage_chars = 200;
  for (const char* bad : {"0", "-3", "1.5", "many"}) {
    for (const bool run : {true, false}) {
      SCOPED_TRACE(std::string(run ? "run" : "check") + " --max-cases " + bad);
      const Ran ran = roverlab(
          scratch, run ? std::vector<std::string>{"run", study.string(), "-o", h5.string(),
                                                  "--max-cases", bad}
                       : std::vector<std::string>{"check", study.string(), "--max-cases", bad});
      EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
      EXPECT_NE(ran.err.find("--max-cases"), std::string::npos) << ran.err;
      EXPECT_NE(ran.err.find("expected a whole number >= 1, found \"" + std::string(bad) + "\""),
                std::string::npos)
          << ran.err;
      EXPECT_LT(ran.err.find('\n'), kShortMessage_chars) << ran.err;
    }
  }
  for (const char* bad : {"nan", "inf", "0", "-1", "1e999", "soon"}) {
    SCOPED_TRACE(bad);
    const Ran ran = roverlab(scratch, {"run", study.string(), "-o", h5.string(),
                                       "--checkpoint-seconds", bad});
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
    EXPECT_NE(ran.err.find("--checkpoint-seconds"), std::string::npos) << ran.err;
    EXPECT_NE(ran.err.find("expected a finite number of seconds > 0"), std::string::npos)
        << ran.err;
    EXPECT_FALSE(fs::exists(h5));
  }
}

// A --set value JSON cannot hold is bad input (exit 2) naming the --set argument and the
// pointer, as the same value in the study file is; a bare word is still a string.
TEST(RunHardening, SetValuesThatAreNoFiniteJsonNumbersAreBadInput) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  for (const char* value : {"1e999", "-1e999", "nan", "inf", "+5", "0x10"}) {
    for (const bool run : {true, false}) {
      SCOPED_TRACE(std::string(run ? "run " : "check ") + value);
      const std::string set = std::string("/vertical_load_N=") + value;
      const Ran ran = roverlab(
          scratch, run ? std::vector<std::string>{"run", study.string(), "-o", h5.string(),
                                                  "--set", set}
                       : std::vector<std::string>{"check", study.string(), "--set", set});
      EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
      EXPECT_NE(ran.err.find("--set: /vertical_load_N: expected a finite JSON number (--set " +
                             set + ")"),
                std::string::npos)
          << ran.err;
      EXPECT_FALSE(fs::exists(h5));
    }
  }
  // The file with the same value: exit 2 with a pointer too.
  const fs::path in_file = scratch.path() / "big.json";
  std::string text = table4_text();
  const std::string key = "\"vertical_load_N\":";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find_first_of(",}", at);
  ASSERT_NE(end, std::string::npos);
  text.replace(at + key.size(), end - at - key.size(), " 1e999");
  std::ofstream(in_file, std::ios::binary) << text;
  const Ran from_file = roverlab(scratch, {"check", in_file.string()});
  EXPECT_EQ(from_file.exit_code, kExitBadInput) << from_file.err;
  EXPECT_NE(from_file.err.find(in_file.string() + ": "), std::string::npos) << from_file.err;
  // Words stay strings, also those that begin with a digit.
  const Ran words = roverlab(scratch, {"check", study.string(), "--set", "/mode=dynamic", "--set",
                                       "/description=2024 run"});
  EXPECT_EQ(words.exit_code, kExitOk) << words.err;
}

// A --set value nested deeper than the study files may be is bad input at its pointer, for
// check and run alike (a 30 000-level value would overflow the stack in the resolved dump).
TEST(RunHardening, DeeplyNestedSetValueIsBadInput) {
  const test::ScratchDir scratch;
  const fs::path study = write_study(scratch);
  const fs::path h5 = scratch.path() / "r.h5";
  const std::string deep = std::string(30000, '[') + std::string(30000, ']');
  for (const bool run : {true, false}) {
    SCOPED_TRACE(run ? "run" : "check");
    const std::string set = "/description=" + deep;
    const Ran ran = roverlab(
        scratch, run ? std::vector<std::string>{"run", study.string(), "-o", h5.string(), "--set", set}
                     : std::vector<std::string>{"check", study.string(), "--set", set});
    EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err.substr(0, 400);
    EXPECT_NE(ran.err.find("--set: /description: expected a value nested at most"),
              std::string::npos)
        << ran.err.substr(0, 400);
    EXPECT_FALSE(fs::exists(h5));
  }
}

// NUL bytes: after a valid document, or inside a string. `check` and `run` agree: bad input
// naming the file and the position, found at load time (no case runs, no file is written).
TEST(RunHardening, NulBytesInTheStudyFileAreBadInputForCheckAndRun) {
  const test::ScratchDir scratch;
  const std::string text = table4_text();
  const auto quote = text.find("\"study\"");
  ASSERT_NE(quote, std::string::npos);
  std::string inside = text;
  inside.insert(quote + 3, std::string(1, '\0'));  // "st\0udy"
  const std::vector<std::pair<std::string, std::string>> files = {
      {"trailing.json", text + std::string(1, '\0') + "garbage"},
      {"trailing_only.json", text + std::string(1, '\0')},
      {"inside.json", inside}};
  for (const auto& [name, content] : files) {
    SCOPED_TRACE(name);
    const fs::path path = scratch.path() / name;
    std::ofstream(path, std::ios::binary) << content;
    ASSERT_EQ(fs::file_size(path), content.size());
    const fs::path h5 = scratch.path() / (name + ".h5");
    for (const std::vector<std::string>& command :
         {std::vector<std::string>{"check", path.string()},
          std::vector<std::string>{"run", path.string(), "-o", h5.string()}}) {
      const Ran ran = roverlab(scratch, command);
      EXPECT_EQ(ran.exit_code, kExitBadInput) << command[0] << ": " << ran.err;
      EXPECT_NE(ran.err.find(path.string() + ": (document): expected a JSON text without NUL "
                             "bytes, found a NUL byte at line "),
                std::string::npos)
          << ran.err;
    }
    EXPECT_FALSE(fs::exists(h5));
    expect_nothing_written(h5);
  }
}

}  // namespace
}  // namespace roverlab::app
