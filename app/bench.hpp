// `roverlab bench`: the speed figures of docs/file-formats.md "Speed figures", measured like
// `openssl speed` (median of repeated timed batches on one thread; the machine may be shared,
// so the median is quoted).
#pragma once

#include <ostream>

namespace roverlab::app {

struct BenchOptions {
  bool json = false;
  /// Timed batches per figure; the median is reported.
  int repetitions = 7;
  /// Target wall time of one batch [s].
  double batch_time_s = 0.2;
};

int bench_command(const BenchOptions& options, std::ostream& out);

}  // namespace roverlab::app
