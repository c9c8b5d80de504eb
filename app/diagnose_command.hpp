// `roverlab diagnose`: the sim-to-real gap diagnosis on measured data, or its self-test on
// synthetic data with a withheld effect. Exit codes as in docs/architecture.md (0, 2 bad
// input, 3 I/O).
#pragma once

#include <optional>
#include <ostream>
#include <string>

namespace roverlab::app {

struct DiagnoseArguments {
  std::optional<std::string> measured;
  std::optional<std::string> setup;
  std::optional<std::string> out_dir;
  bool selftest = false;
  bool quick = false;  // selftest: fewer seeds (for the ctest smoke run)
  int threads = 0;
};

int diagnose_command(const DiagnoseArguments& args, std::ostream& out, std::ostream& err);

}  // namespace roverlab::app
