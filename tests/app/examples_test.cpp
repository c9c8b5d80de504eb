// Every example study in studies/examples/ passes `roverlab check`; the built-in default study
// is the ExoMars maximum-slope example (a rover design comparison).
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "app/run_command.hpp"
#include "studies/study.hpp"
#include "sweep/sweep_study.hpp"

namespace roverlab::app {
namespace {

namespace fs = std::filesystem;

TEST(Examples, EveryExampleFilePassesCheck) {
  const fs::path dir = fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    ++files;
    SCOPED_TRACE(entry.path().filename().string());
    std::ostringstream out, err;
    EXPECT_EQ(check_command({entry.path().string(), {}, kDefaultMaxCases}, out, err), kExitOk)
        << err.str();
    EXPECT_NE(out.str().find("valid"), std::string::npos);
  }
  EXPECT_GE(files, 2);
}

TEST(Examples, DefaultStudyIsTheExomarsMaxSlopeExample) {
  const auto example = studies::read_study_file(
      fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples/exomars_max_slope.json");
  const auto builtin = studies::default_study_source();
  EXPECT_EQ(input::Json::parse(example.text), input::Json::parse(builtin.text));
  // A rover design comparison: driving and walking on two soils.
  const auto study = sweep::parse_study_or_sweep(input::parse_json_text(builtin.text, builtin.path),
                                                 builtin.path, kDefaultMaxCases);
  EXPECT_EQ(study->type(), "max_slope");
  EXPECT_EQ(study->case_count(), 4u);
}

}  // namespace
}  // namespace roverlab::app
