// The run, check, soils and bench commands: exit codes, files written, summary, and the
// process-level contract of the roverlab binary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/wait.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/bench.hpp"
#include "app/run_command.hpp"
#include "common/json_fields.hpp"
#include "results_schema/journal.hpp"
#include "results_schema/results_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

// Same doubles bit for bit (NaN metrics of failed or not-applicable values included).
bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// The fast single-wheel study of most run tests (7 quasi-static cases).
std::string table4_study() {
  return std::string(ROVERLAB_SOURCE_DIR) + "/studies/examples/single_wheel_table4.json";
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(RunCommand, DefaultStudyWritesResultsAndCsv) {
  // The built-in default: the ExoMars maximum slope driving and walking on two soils.
  const test::ScratchDir scratch;
  const fs::path h5 = scratch.path() / "default_test.h5";
  const fs::path csv = scratch.path() / "default_test.csv";
  RunArguments args;
  args.output_h5 = h5.string();
  args.csv = csv.string();
  args.threads = 2;
  args.quiet = true;
  std::ostringstream out, err;
  ASSERT_EQ(run_command(args, out, err), kExitOk) << err.str();
  EXPECT_NE(out.str().find("4 cases, 4 ok, 0 failed"), std::string::npos) << out.str();
  // The summary says where the results are.
  EXPECT_NE(out.str().find(h5.string()), std::string::npos) << out.str();
  EXPECT_NE(out.str().find(csv.string()), std::string::npos) << out.str();

  const results::ResultsFile file = results::read_results(h5);
  EXPECT_EQ(file.schema_name, "roverlab.results");
  EXPECT_EQ(file.header.study_type, "max_slope");
  ASSERT_EQ(file.cases.size(), 4u);
  for (const auto& c : file.cases) EXPECT_EQ(c.status, results::CaseStatus::ok) << c.message;
  EXPECT_FALSE(file.header.resolved_json.empty());

  const std::string text = read_text(csv);
  const std::string header = text.substr(0, text.find('\n'));
  EXPECT_EQ(header.rfind("/soil,/locomotion,/duration_s,rover,soil,locomotion,", 0), 0u) << header;
  EXPECT_NE(header.find("max_slope_deg"), std::string::npos) << header;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 5);
}

TEST(RunCommand, CsvValuesRoundTripTheHdf5Values) {
  const test::ScratchDir scratch;
  const fs::path h5 = scratch.path() / "roundtrip_test.h5";
  const fs::path csv = scratch.path() / "roundtrip_test.csv";
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = h5.string();
  args.csv = csv.string();
  args.quiet = true;
  std::ostringstream out, err;
  ASSERT_EQ(run_command(args, out, err), kExitOk) << err.str();
  const results::ResultsFile file = results::read_results(h5);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  for (const auto& record : file.cases) {
    ASSERT_TRUE(std::getline(in, line));
    std::stringstream cells(line);
    std::string cell;
    for (int column = 0; column < 5; ++column) std::getline(cells, cell, ',');
    EXPECT_EQ(std::stod(cell), record.metrics[0]);  // drawbar_pull_N, exactly
  }
}

TEST(RunCommand, SetOverridesApplyBeforeParsing) {
  const test::ScratchDir scratch;
  const fs::path h5 = scratch.path() / "set_test.h5";
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = h5.string();
  args.quiet = true;
  args.overrides = {"/vertical_load_N=80", "/slips=[0.1,0.2]", "/soil=cloddy",
                    "/effects={\"grousers\": {}}"};
  std::ostringstream out, err;
  ASSERT_EQ(run_command(args, out, err), kExitOk) << err.str();
  const results::ResultsFile file = results::read_results(h5);
  ASSERT_EQ(file.cases.size(), 2u);
  EXPECT_EQ(file.cases[0].parameters[3], 80.0);
  EXPECT_EQ(file.cases[0].labels[0], "cloddy");
}

TEST(RunCommand, BadSetOverrideIsBadInput) {
  const test::ScratchDir scratch;
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = (scratch.path() / "badset.h5").string();
  args.overrides = {"/no/such/parent=1", "nonsense"};
  std::ostringstream out, err;
  EXPECT_EQ(run_command(args, out, err), kExitBadInput);
  EXPECT_NE(err.str().find("/no/such/parent"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("\"nonsense\""), std::string::npos) << err.str();
}

TEST(RunCommand, UnwritableOutputIsAnIoError) {
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = "/nonexistent-dir/x/results.h5";
  args.quiet = true;
  std::ostringstream out, err;
  EXPECT_EQ(run_command(args, out, err), kExitInternal);
  EXPECT_NE(err.str().find("cannot write results"), std::string::npos) << err.str();
}

TEST(RunCommand, FailedCaseIsRecordedAndOthersKept) {
  const test::ScratchDir scratch;
  // 5000 N on the small wheel exceeds the bearing capacity at every slip: each case fails
  // with no_equilibrium; the run still completes, writes every case and exits 1.
  const fs::path h5 = scratch.path() / "fail_test.h5";
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = h5.string();
  args.quiet = true;
  args.overrides = {"/vertical_load_N=5000", "/slips=[0.1,0.2]"};
  std::ostringstream out, err;
  EXPECT_EQ(run_command(args, out, err), kExitCasesFailed) << err.str();
  const results::ResultsFile file = results::read_results(h5);
  ASSERT_EQ(file.cases.size(), 2u);
  EXPECT_EQ(file.cases[0].status, results::CaseStatus::failed_no_equilibrium);
  EXPECT_NE(file.cases[0].message.find("axle"), std::string::npos);
}

TEST(RunCommand, MaxCasesRefusesLargeStudies) {
  const test::ScratchDir scratch;
  RunArguments args;
  args.study_file = table4_study();
  args.output_h5 = (scratch.path() / "max.h5").string();
  args.max_cases = 3;
  std::ostringstream out, err;
  EXPECT_EQ(run_command(args, out, err), kExitBadInput);
  EXPECT_NE(err.str().find("--max-cases"), std::string::npos);
}

TEST(SoilsCommand, ListsEveryPaperSoilWithSource) {
  std::ostringstream out;
  EXPECT_EQ(soils_command(false, out), kExitOk);
  for (const char* name : {"cloddy", "mixed_drift_cloddy", "mit_dry_sand_measured",
                           "mit_dry_sand_tuned", "cmu_sand"}) {
    EXPECT_NE(out.str().find(name), std::string::npos) << name;
  }
  EXPECT_NE(out.str().find("source:"), std::string::npos);
  std::ostringstream json;
  EXPECT_EQ(soils_command(true, json), kExitOk);
  const auto list = input::Json::parse(json.str());
  EXPECT_GE(list.size(), 8u);
}

TEST(BenchCommand, JsonHasTheFoundationFigures) {
  BenchOptions options;
  options.json = true;
  options.repetitions = 1;
  options.batch_time_s = 0.01;  // a smoke run: the figures are measured by `roverlab bench`
  std::ostringstream out;
  EXPECT_EQ(bench_command(options, out), 0);
  const auto report = input::Json::parse(out.str());
  EXPECT_GT(report.at("wheel_soil_eval_ns").get<double>(), 0.0);
  EXPECT_GT(report.at("single_wheel_curve_ms").get<double>(), 0.0);
}

TEST(Binary, ExitCodesAndVersion) {
  const std::string exe = ROVERLAB_EXE;
  EXPECT_EQ(std::system((exe + " --version > /dev/null").c_str()), 0);
  const std::string bad =
      std::string(ROVERLAB_SOURCE_DIR) + "/tests/data/bad_configs/unknown_key.json";
  const int status = std::system((exe + " check " + bad + " 2> /dev/null").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const int unknown = std::system((exe + " frobnicate 2> /dev/null > /dev/null").c_str());
  ASSERT_TRUE(WIFEXITED(unknown));
  EXPECT_EQ(WEXITSTATUS(unknown), 2);
}

}  // namespace
}  // namespace roverlab::app

namespace roverlab::app {
namespace {

// Results must not depend on the thread count (docs/architecture.md): the same study on 1, 2 and 4
// threads writes identical case datasets (everything but provenance) and an identical CSV file.
TEST(RunCommand, ResultsDoNotDependOnThreadCount) {
  const test::ScratchDir scratch;
  const std::string dynamic_study = std::string(ROVERLAB_SOURCE_DIR) + "/studies/examples/single_wheel_cmu_smooth.json";
  std::vector<results::ResultsFile> files;
  std::vector<std::string> csvs;
  for (const int threads : {1, 2, 4}) {
    const fs::path h5 = scratch.path() / ("threads_" + std::to_string(threads) + ".h5");
    const fs::path csv = scratch.path() / ("threads_" + std::to_string(threads) + ".csv");
    RunArguments args;
    args.study_file = dynamic_study;
    args.output_h5 = h5.string();
    args.csv = csv.string();
    args.threads = threads;
    args.quiet = true;
    // Dynamic mode too, so the ODE path is covered (one world per case, per-thread data).
    args.overrides = {"/mode=\"dynamic\"", "/slips=[-0.5,0.2,0.5,0.8]", "/dynamic={\"settle_time_s\": 1.0, \"average_time_s\": 1.0}"};
    std::ostringstream out, err;
    ASSERT_EQ(run_command(args, out, err), kExitOk) << err.str();
    files.push_back(results::read_results(h5));
    csvs.push_back(read_text(csv));
  }
  for (std::size_t f = 1; f < files.size(); ++f) {
  ASSERT_EQ(files[0].cases.size(), files[f].cases.size());
  EXPECT_EQ(files[0].header.resolved_json, files[f].header.resolved_json);
  for (std::size_t i = 0; i < files[0].cases.size(); ++i) {
    const auto& a = files[0].cases[i];
    const auto& b = files[f].cases[i];
    EXPECT_EQ(a.case_id, b.case_id);
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.parameters, b.parameters);
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_EQ(a.resolved_case_json, b.resolved_case_json);
    EXPECT_TRUE(bit_identical(a.metrics, b.metrics)) << "case " << i;
  }
  EXPECT_EQ(csvs[0], csvs[f]);
  }
}

}  // namespace
}  // namespace roverlab::app

namespace roverlab::app {
namespace {

// --shard K/N partitions the cases deterministically; merging the shards gives the file of a
// single-machine run (everything but provenance identical).
TEST(ShardAndMerge, MergedShardsEqualASingleRun) {
  const test::ScratchDir scratch;
  auto run_to = [](const fs::path& h5, int k, int n) {
    RunArguments args;
    args.study_file = table4_study();
    args.output_h5 = h5.string();
    args.quiet = true;
    args.shard_index = k;
    args.shard_count = n;
    std::ostringstream out, err;
    EXPECT_EQ(run_command(args, out, err), kExitOk) << err.str();
  };
  const fs::path whole = scratch.path() / "whole.h5";
  run_to(whole, 1, 1);
  std::vector<std::string> shards;
  for (int k = 1; k <= 3; ++k) {
    shards.push_back((scratch.path() / ("shard_" + std::to_string(k) + ".h5")).string());
    run_to(shards.back(), k, 3);
  }
  EXPECT_EQ(results::read_results(shards[0]).cases.size(), 3u);  // ids 0, 3, 6 of 7
  const fs::path merged = scratch.path() / "merged.h5";
  std::ostringstream out, err;
  ASSERT_EQ(merge_command(merged.string(), shards, out, err), kExitOk) << err.str();
  const auto a = results::read_results(whole);
  const auto b = results::read_results(merged);
  EXPECT_EQ(a.header.resolved_json, b.header.resolved_json);
  ASSERT_EQ(a.cases.size(), b.cases.size());
  for (std::size_t i = 0; i < a.cases.size(); ++i) {
    EXPECT_EQ(a.cases[i].case_id, b.cases[i].case_id);
    EXPECT_TRUE(bit_identical(a.cases[i].metrics, b.cases[i].metrics)) << "case " << i;
    EXPECT_EQ(a.cases[i].parameters, b.cases[i].parameters);
    EXPECT_EQ(a.cases[i].resolved_case_json, b.cases[i].resolved_case_json);
  }
  // The same shard twice is refused.
  std::ostringstream out2, err2;
  EXPECT_EQ(merge_command((scratch.path() / "bad_merge.h5").string(), {shards[0], shards[0]}, out2, err2),
            kExitBadInput);
  EXPECT_NE(err2.str().find("more than one shard"), std::string::npos) << err2.str();
}

TEST(ShardAndMerge, ShardArgumentIsValidated) {
  int k = 0, n = 0;
  EXPECT_TRUE(parse_shard("2/5", k, n));
  EXPECT_EQ(k, 2);
  EXPECT_EQ(n, 5);
  for (const char* bad : {"0/3", "4/3", "a/b", "3", "1/0", "1/3x"}) EXPECT_FALSE(parse_shard(bad, k, n)) << bad;
}

}  // namespace
}  // namespace roverlab::app

#include <csignal>
#include <spawn.h>
#include <thread>

extern char** environ;

namespace roverlab::app {
namespace {

// The slow study of the crash tests: 16 dynamic cases at a fine time step (~3 s in all).
const std::vector<std::string> kSlowOverrides = {
    "/mode=\"dynamic\"", "/slips=[0.05,0.1,0.15,0.2,0.25,0.3,0.35,0.4,0.45,0.5,0.55,0.6,0.65,0.7,0.75,0.8]",
    "/dynamic={\"time_step_s\": 0.0002, \"settle_time_s\": 1.0, \"average_time_s\": 1.0}"};

// Starts `roverlab run` on the slow study writing `output`; sends `signal` once some cases are
// journalled; returns the wait status.
int run_and_signal(const fs::path& output, int signal) {
  fs::remove(output);
  fs::remove(output.string() + ".journal");
  std::vector<std::string> argv_text = {ROVERLAB_EXE, "run", table4_study(), "-o", output.string(),
                                        "--quiet", "--threads", "2", "--checkpoint-seconds", "0.2"};
  for (const auto& o : kSlowOverrides) {
    argv_text.push_back("--set");
    argv_text.push_back(o);
  }
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  EXPECT_EQ(posix_spawn(&pid, ROVERLAB_EXE, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  // Signal once some cases are journalled (or after 20 s at most).
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (fs::exists(output.string() + ".journal") && fs::file_size(output.string() + ".journal") > 400) break;
  }
  kill(pid, signal);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// Crash safety (README "Crash safety"): a run killed with SIGKILL leaves a readable results
// file and a journal; `--resume` finishes with every case exactly once and results identical
// to an uninterrupted run.
TEST(CrashSafety, KillNineThenResumeEqualsAnUninterruptedRun) {
  const test::ScratchDir scratch;
  const std::string study = table4_study();
  const std::vector<std::string> overrides = kSlowOverrides;
  const fs::path killed = scratch.path() / "killed.h5";
  const int status = run_and_signal(killed, SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";

  // The results file is readable after the kill (the last checkpoint), the journal kept.
  const results::ResultsFile partial = results::read_results(killed);
  ASSERT_TRUE(fs::exists(killed.string() + ".journal"));
  std::cout << "[crash] killed with " << partial.cases.size() << " cases in the file and "
            << results::read_journal(killed.string() + ".journal").records.size()
            << " in the journal\n";

  RunArguments resume;
  resume.study_file = study;
  resume.output_h5 = killed.string();
  resume.overrides = overrides;
  resume.resume = true;
  resume.quiet = true;
  std::ostringstream out, err;
  ASSERT_EQ(run_command(resume, out, err), kExitOk) << err.str();
  EXPECT_NE(out.str().find("resumed from the journal"), std::string::npos) << out.str();
  EXPECT_FALSE(fs::exists(killed.string() + ".journal"));

  RunArguments whole = resume;
  whole.resume = false;
  whole.output_h5 = (scratch.path() / "unkilled.h5").string();
  std::ostringstream out2, err2;
  ASSERT_EQ(run_command(whole, out2, err2), kExitOk) << err2.str();

  const auto a = results::read_results(killed);
  const auto b = results::read_results(*whole.output_h5);
  ASSERT_EQ(a.cases.size(), 16u);
  ASSERT_EQ(b.cases.size(), 16u);
  for (std::size_t i = 0; i < a.cases.size(); ++i) {
    EXPECT_EQ(a.cases[i].case_id, static_cast<std::int64_t>(i));  // every case exactly once
    EXPECT_TRUE(bit_identical(a.cases[i].metrics, b.cases[i].metrics)) << "case " << i;
    EXPECT_EQ(a.cases[i].resolved_case_json, b.cases[i].resolved_case_json);
  }
}

}  // namespace
}  // namespace roverlab::app

namespace roverlab::app {
namespace {

// Ctrl-C: running cases finish, the finished ones are kept in a readable file, the journal
// stays for --resume, exit code 1.
TEST(CrashSafety, InterruptStopsCleanlyAndKeepsFinishedCases) {
  const test::ScratchDir scratch;
  const fs::path interrupted = scratch.path() / "interrupted.h5";
  const int status = run_and_signal(interrupted, SIGINT);
  ASSERT_TRUE(WIFEXITED(status)) << "SIGINT must end the run through its own exit path";
  EXPECT_EQ(WEXITSTATUS(status), kExitCasesFailed);
  const results::ResultsFile file = results::read_results(interrupted);
  EXPECT_GT(file.cases.size(), 0u);
  EXPECT_LT(file.cases.size(), 16u);
  EXPECT_TRUE(fs::exists(interrupted.string() + ".journal"));
}

}  // namespace
}  // namespace roverlab::app
