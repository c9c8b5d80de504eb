// Every bad study file in tests/data/bad_configs/ is rejected with exit code 2 and its expected
// messages (file, JSON Pointer, expected, found), all errors of a file at once.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/run_command.hpp"
#include "tests/support/expected_files.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

TEST(BadConfigs, EveryFileIsRejectedWithItsExpectedMessages) {
  const int files = test::check_expected_files(
      fs::path(ROVERLAB_SOURCE_DIR) / "tests/data/bad_configs", [](const fs::path& path) {
        std::ostringstream out, err;
        EXPECT_EQ(check_command({path.string(), {}, kDefaultMaxCases}, out, err), kExitBadInput);
        return err.str();
      });
  EXPECT_GE(files, 15);
}

TEST(BadConfigs, RunRejectsBadInputBeforeWritingAnything) {
  const fs::path bad = fs::path(ROVERLAB_SOURCE_DIR) / "tests/data/bad_configs/wrong_type.json";
  const test::ScratchDir scratch;
  const fs::path out_file = scratch.path() / "bad_run.h5";
  RunArguments args;
  args.study_file = bad.string();
  args.output_h5 = out_file.string();
  args.quiet = true;
  std::ostringstream out, err;
  EXPECT_EQ(run_command(args, out, err), kExitBadInput);
  EXPECT_FALSE(fs::exists(out_file));
}

}  // namespace
}  // namespace roverlab::app
