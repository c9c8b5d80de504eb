// Inputs from a fuzz pass that crashed, aborted or hung the roverlab binary. Each runs in a
// child process, so a crash or an abort shows as a failed expectation (a signal instead of an
// exit code), not as the death of the test binary; each must end with exit 2 and a message
// naming the file and the JSON Pointer.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "results_schema/results_file.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

// Nesting of the crash report (python3 -c "print('['*60000+']'*60000)").
constexpr int kDeepNesting = 60000;

struct Outcome {
  bool exited = false;  // false: killed by a signal (a crash or abort())
  int code = -1;
  std::string stderr_text;
};

Outcome run_binary(const std::vector<std::string>& arguments, const fs::path& scratch) {
  std::vector<std::string> argv{ROVERLAB_EXE};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  test::ChildOptions options;
  options.stderr_path = scratch / "stderr.txt";
  const pid_t pid = test::spawn_child(argv, options);
  EXPECT_GT(pid, 0);
  const int status = test::wait_child(pid);
  Outcome outcome;
  outcome.exited = WIFEXITED(status);
  outcome.code = outcome.exited ? WEXITSTATUS(status) : -1;
  outcome.stderr_text = test::read_file_text(options.stderr_path);
  return outcome;
}

fs::path source(const std::string& relative) { return fs::path(ROVERLAB_SOURCE_DIR) / relative; }

TEST(Hardening, DeeplyNestedFileIsBadInputForCheckRunAndDiagnose) {
  const test::ScratchDir dir;
  const fs::path deep = dir.path() / "deep.json";
  std::ofstream(deep) << std::string(kDeepNesting, '[') << std::string(kDeepNesting, ']') << '\n';
  const std::vector<std::vector<std::string>> commands = {
      {"check", deep.string()},
      {"run", deep.string(), "-o", (dir.path() / "out.h5").string(), "--quiet"},
      {"diagnose", "--measured", source("tests/data/measured/good_minimal.csv").string(),
       "--setup", deep.string(), "--out", (dir.path() / "diagnosis").string()}};
  for (const auto& command : commands) {
    const Outcome outcome = run_binary(command, dir.path());
    EXPECT_TRUE(outcome.exited) << command[0] << " was killed by a signal";
    EXPECT_EQ(outcome.code, 2) << command[0] << "\n" << outcome.stderr_text;
    EXPECT_NE(outcome.stderr_text.find("deep.json: (document): expected arrays and objects nested "
                                       "at most 100 levels deep, found level 101 opened at line 1, "
                                       "column 101"),
              std::string::npos)
        << command[0] << "\n" << outcome.stderr_text;
  }
  EXPECT_FALSE(fs::exists(dir.path() / "out.h5"));
}

// The ODE-abort and hang examples: `run` rejects them before any case starts (check's rules).
TEST(Hardening, AbortAndHangExamplesAreRejectedByRunBeforeAnyCase) {
  const test::ScratchDir dir;
  for (const char* name :
       {"dynamic_damping_ratio_huge", "dynamic_durations_and_mass_out_of_range",
        "rover_chassis_astronomical_values", "rover_max_slope_tolerance_unresolvable",
        "rover_obstacle_tolerance_unresolvable", "wheel_radius_denormal"}) {
    const fs::path file = source(std::string("tests/data/bad_configs/") + name + ".json");
    const fs::path h5 = dir.path() / (std::string(name) + ".h5");
    const Outcome outcome = run_binary({"run", file.string(), "-o", h5.string(), "--quiet"},
                                       dir.path());
    EXPECT_TRUE(outcome.exited) << name << " was killed by a signal";
    EXPECT_EQ(outcome.code, 2) << name << "\n" << outcome.stderr_text;
    EXPECT_NE(outcome.stderr_text.find(std::string(name) + ".json: /"), std::string::npos)
        << name << "\n" << outcome.stderr_text;
    EXPECT_FALSE(fs::exists(h5)) << name;
  }
}

// A sweep with one such point is refused as a whole, naming the point, before any case runs
// (so it can never abort halfway and leave a run that --resume cannot finish).
TEST(Hardening, SweepWithOneAbortingPointIsRejectedNamingThePoint) {
  const test::ScratchDir dir;
  const fs::path sweep = dir.path() / "sweep.json";
  std::ofstream(sweep) << R"({"study": "single_wheel", "mode": "dynamic",
    "wheel": {"radius_m": 0.1, "width_m": 0.06}, "soil": "mit_dry_sand_tuned",
    "vertical_load_N": 50, "slips": [0.2], "dynamic": {"damping_ratio": 1.0},
    "sweep": {"grid": [{"pointer": "/dynamic/damping_ratio", "values": [1.0, 1e200, 0.5]}]}})";
  const Outcome outcome = run_binary({"check", sweep.string()}, dir.path());
  EXPECT_TRUE(outcome.exited);
  EXPECT_EQ(outcome.code, 2) << outcome.stderr_text;
  EXPECT_NE(outcome.stderr_text.find("sweep.json: /dynamic/damping_ratio (sweep point 1: "
                                     "/dynamic/damping_ratio = 1e+200): expected a number in "
                                     "[0, 10] [-], found 1e+200"),
            std::string::npos)
      << outcome.stderr_text;
}

// Inside the ranges a run can still diverge (10 times critical damping on a 10 ms step is an
// unstable explicit damper): those cases fail with a recorded status, the others finish, and
// the run ends normally with exit 1.
TEST(Hardening, DivergingCasesOfASweepFailAloneAndTheRunFinishes) {
  const test::ScratchDir dir;
  const fs::path sweep = dir.path() / "diverging.json";
  std::ofstream(sweep) << R"({"study": "single_wheel", "mode": "dynamic",
    "wheel": {"radius_m": 0.1, "width_m": 0.06}, "soil": "mit_dry_sand_tuned",
    "vertical_load_N": 50, "slips": [0.2, 0.5],
    "dynamic": {"damping_ratio": 1.0, "time_step_s": 0.01},
    "sweep": {"grid": [{"pointer": "/dynamic/damping_ratio", "values": [1.0, 10.0]}]}})";
  const fs::path h5 = dir.path() / "diverging.h5";
  const Outcome outcome =
      run_binary({"run", sweep.string(), "-o", h5.string(), "--quiet"}, dir.path());
  EXPECT_TRUE(outcome.exited) << "killed by a signal";
  EXPECT_EQ(outcome.code, 1) << outcome.stderr_text;
  const results::ResultsFile file = results::read_results(h5);
  ASSERT_EQ(file.cases.size(), 4u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(file.cases[i].status, results::CaseStatus::ok) << i << ": " << file.cases[i].message;
  }
  for (std::size_t i = 2; i < 4; ++i) {
    EXPECT_EQ(file.cases[i].status, results::CaseStatus::failed_nonfinite) << i;
    EXPECT_NE(file.cases[i].message.find("'wheel'"), std::string::npos) << file.cases[i].message;
  }
}

}  // namespace
}  // namespace roverlab::app
