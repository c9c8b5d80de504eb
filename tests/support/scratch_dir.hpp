// Test support: a directory of the running test's own under the system's temporary directory,
// created by mkdtemp (a fresh unique name: parallel runs of the suite and repeated tests never
// share it), named after the test for whoever finds one left behind, removed when it goes out
// of scope.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cerrno>
#include <filesystem>
#include <string>
#include <system_error>

namespace roverlab::test {

class ScratchDir {
 public:
  ScratchDir() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string test = info != nullptr ? info->name() : "test";
    for (char& c : test) {
      if (c == '/') c = '_';  // parameterised tests are named "Name/0"
    }
    std::string name =
        (std::filesystem::temp_directory_path() / ("roverlab_" + test + "_XXXXXX")).string();
    if (mkdtemp(name.data()) == nullptr) {
      throw std::system_error(errno, std::generic_category(), "mkdtemp " + name);
    }
    path_ = name;
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace roverlab::test
