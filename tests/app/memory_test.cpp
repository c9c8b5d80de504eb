// Memory of a huge sweep: `roverlab check` of a 10^9-case grid (three axes of 1000 values)
// runs in a child process whose peak resident set (getrusage via wait4, ru_maxrss) must stay
// far below what any per-point storage would take (8 bytes per point = 8 GB). The child must
// succeed and print the case count, so a check that fails early cannot pass for a lean one.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/json_fields.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

// Peak resident set allowed for the check [bytes]: the process itself (libraries, one parsed
// study, the spec with 3000 values) takes ~20 MB; 200 MB leaves room for allocator slack and
// is 40 times below the 8 GB one 8-byte entry per point would take.
constexpr long kMaxPeakResident_bytes = 200L * 1024 * 1024;
// Peak resident set below which the measurement itself is suspect [bytes]: any process that
// parsed a study with this binary's libraries holds more than 1 MB.
constexpr long kMinPlausibleResident_bytes = 1L * 1024 * 1024;

struct ChildRun {
  int status = -1;
  long peak_resident_bytes = 0;
  std::string out;
};

// Runs argv with stdout to `out_path`; waits with wait4 for the child's own peak RSS.
ChildRun run_measured(const std::vector<std::string>& argv, const fs::path& out_path) {
  std::vector<std::string> args = argv;
  std::vector<char*> pointers;
  for (std::string& a : args) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  const std::string out = out_path.string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int out_fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null_fd = open("/dev/null", O_WRONLY);
    if (out_fd < 0 || null_fd < 0 || dup2(out_fd, 1) < 0 || dup2(null_fd, 2) < 0) _exit(126);
    execv(pointers[0], pointers.data());
    _exit(127);
  }
  ChildRun run;
  if (pid < 0) return run;
  rusage usage{};
  while (wait4(pid, &run.status, 0, &usage) < 0) {
  }
  run.peak_resident_bytes = usage.ru_maxrss * 1024L;  // Linux: kilobytes
  run.out = test::read_file_text(out_path);
  return run;
}

TEST(HugeSweep, CheckOfABillionCasesHoldsNoPerPointMemory) {
  const test::ScratchDir dir;
  input::Json loads = input::Json::array(), radii = input::Json::array(),
              widths = input::Json::array();
  for (int k = 0; k < 1000; ++k) {
    loads.push_back(20.0 + 0.05 * k);
    radii.push_back(0.08 + 0.00004 * k);
    widths.push_back(0.05 + 0.00002 * k);
  }
  input::Json study = {
      {"study", "single_wheel"},
      {"wheel", {{"radius_m", 0.1}, {"width_m", 0.06}}},
      {"soil", "mit_dry_sand_tuned"},
      {"vertical_load_N", 50.0},
      {"slips", {0.2}},
      {"sweep",
       {{"grid",
         {{{"pointer", "/vertical_load_N"}, {"values", loads}},
          {{"pointer", "/wheel/radius_m"}, {"values", radii}},
          {{"pointer", "/wheel/width_m"}, {"values", widths}}}}}}};
  const fs::path file = dir.path() / "huge.json";
  std::ofstream(file) << study.dump();

  const ChildRun run = run_measured(
      {ROVERLAB_EXE, "check", file.string(), "--max-cases", "1000000000"}, dir.path() / "out.txt");
  ASSERT_TRUE(WIFEXITED(run.status)) << run.status;
  ASSERT_EQ(WEXITSTATUS(run.status), 0) << run.out;
  EXPECT_NE(run.out.find("1000000000 cases"), std::string::npos) << run.out;
  std::cout << "[ memory   ] check of 10^9 cases: peak resident " << run.peak_resident_bytes
            << " bytes\n";
  EXPECT_GT(run.peak_resident_bytes, kMinPlausibleResident_bytes);
  EXPECT_LT(run.peak_resident_bytes, kMaxPeakResident_bytes);
}

}  // namespace
}  // namespace roverlab::app
