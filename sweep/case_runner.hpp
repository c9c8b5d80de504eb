// Runs the cases of a study on oneTBB, one case per task, and hands each finished case to a
// single consumer in case-id order (the HDF5 writer: Debian's HDF5 is not thread-safe, so
// exactly one thread writes; docs/architecture.md). A case's result depends only on the case: the
// scheduler adds no shared state, so results do not depend on the thread count or order.
#pragma once

#include <cstddef>
#include <atomic>
#include <functional>
#include <vector>

#include "studies/study.hpp"

namespace roverlab::sweep {

struct RunOptions {
  /// Worker threads (>= 1); 0 = all cores.
  int threads = 0;
  /// Deterministic N-way partition (--shard K/N): run only the cases whose id % count equals
  /// index - 1 (round-robin, so shards get similar mixes). count 1 = every case.
  int shard_index = 1;
  int shard_count = 1;
  /// Cases already done (e.g. by an interrupted run being resumed), ascending: not run again.
  std::vector<std::size_t> done_ids;
  /// Set (e.g. by a SIGINT handler) to stop: cases not started are skipped; those running
  /// finish and are consumed.
  const std::atomic<bool>* stop = nullptr;
};

/// The case ids a run with `options` covers, ascending (shard minus done_ids).
[[nodiscard]] std::vector<std::size_t> shard_cases(std::size_t case_count, const RunOptions& options);

/// One finished case as the consumer sees it.
struct FinishedCase {
  std::size_t index = 0;
  studies::CaseOutcome outcome;
  double wall_time_s = 0.0;  // provenance only
};

/// Runs the cases of shard_cases(study.case_count(), options) and calls `consume` on the
/// calling thread, in id order, as soon as each prefix of those cases is complete. After a
/// stop, the cases that did finish are still consumed (in id order). Returns the number of
/// cases skipped because of a stop. `consume` may throw (e.g. an I/O error):
/// the remaining cases are cancelled and the exception is rethrown after the workers stop.
/// Exceptions from run_case (which must not throw) are turned into failed_internal outcomes.
std::size_t run_cases(const studies::Study& study, const RunOptions& options,
                      const std::function<void(const FinishedCase&)>& consume);

/// Worker threads `options` resolves to on this machine.
[[nodiscard]] int resolved_thread_count(const RunOptions& options);

}  // namespace roverlab::sweep
