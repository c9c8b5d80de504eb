// The run and check commands as functions (testable without a process): they return the exit
// code (0 done, 1 some cases failed or interrupted, 2 bad input, 3 internal or I/O error) and
// print a one-screen summary to `out`, errors and progress to `err`.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "sweep/batch_run.hpp"

namespace roverlab::app {

inline constexpr int kExitOk = sweep::kExitOk;
inline constexpr int kExitCasesFailed = sweep::kExitCasesFailed;
inline constexpr int kExitBadInput = sweep::kExitBadInput;
inline constexpr int kExitInternal = sweep::kExitInternal;

/// Largest sweep run without --max-cases.
inline constexpr long long kDefaultMaxCases = 100000;

struct RunArguments {
  std::optional<std::string> study_file;  // none: the built-in default study
  std::optional<std::string> output_h5;   // none: <study stem>.h5 in the working directory
  std::optional<std::string> csv;
  int threads = 0;  // 0 = all cores
  std::vector<std::string> overrides;
  long long max_cases = kDefaultMaxCases;
  bool quiet = false;
  bool progress = false;  // stderr is a terminal and not quiet
  int shard_index = 1;    // --shard K/N
  int shard_count = 1;
  bool resume = false;    // --resume: continue from OUT.h5.journal
  double checkpoint_s = 30.0;  // --checkpoint-seconds: least time between HDF5 checkpoints
};

/// Parses "K/N" (1 <= K <= N); false if malformed.
bool parse_shard(const std::string& text, int& index, int& count);

/// `roverlab merge OUT.h5 SHARD.h5...`: joins shard files into one, identical (but for
/// provenance) to a single-machine run. Exit 2 if the shards do not belong together.
int merge_command(const std::string& output, const std::vector<std::string>& shards,
                  std::ostream& out, std::ostream& err);

int run_command(const RunArguments& args, std::ostream& out, std::ostream& err);

struct CheckArguments {
  std::string study_file;
  std::vector<std::string> overrides;
  long long max_cases = kDefaultMaxCases;
};

int check_command(const CheckArguments& args, std::ostream& out, std::ostream& err);

/// `roverlab soils`: the built-in soils with their parameters and sources.
int soils_command(bool json, std::ostream& out);

}  // namespace roverlab::app
