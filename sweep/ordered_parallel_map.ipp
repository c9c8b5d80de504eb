// ordered_parallel_map (declared in case_runner.hpp): blocks of kMapBlock indices are made by
// oneTBB tasks, a window of 2 x threads + 1 blocks ahead, and consumed in order on the calling
// thread (which only consumes, as in run_cases: the HDF5 writer stays on one thread).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

namespace roverlab::sweep {

template <class T>
void ordered_parallel_map(std::size_t count, int threads, const std::function<T(std::size_t)>& make,
                          const std::function<void(T&)>& consume) {
  if (count == 0) return;
  if (threads <= 0) {
    for (std::size_t k = 0; k < count; ++k) {
      T item = make(k);
      consume(item);
    }
    return;
  }
  const int concurrency = threads;
  const std::size_t blocks = (count + kMapBlock - 1) / kMapBlock;
  const std::size_t window = std::min(blocks, static_cast<std::size_t>(2 * concurrency + 1));
  struct Slot {
    std::vector<T> items;
    std::exception_ptr error;
    bool ready = false;
  };
  std::vector<Slot> slots(window);
  std::mutex mutex;
  std::condition_variable done;
  std::atomic<bool> cancelled{false};

  // `concurrency` workers beside this thread (the global limit counts it too).
  const tbb::global_control workers(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(concurrency) + 1);
  tbb::task_arena arena(concurrency, 0);
  tbb::task_group group;
  auto spawn = [&](std::size_t b) {
    arena.execute([&, b] {
      group.run([&, b] {
        std::vector<T> items;
        std::exception_ptr error;
        try {
          const std::size_t end = std::min(count, (b + 1) * kMapBlock);
          items.reserve(end - b * kMapBlock);
          for (std::size_t k = b * kMapBlock; k < end && !cancelled.load(); ++k) {
            items.push_back(make(k));
          }
        } catch (...) {
          error = std::current_exception();
        }
        {
          const std::lock_guard lock(mutex);
          Slot& slot = slots[b % window];
          slot.items = std::move(items);
          slot.error = error;
          slot.ready = true;
        }
        done.notify_one();
      });
    });
  };

  for (std::size_t b = 0; b < window; ++b) spawn(b);
  std::exception_ptr failure;
  for (std::size_t b = 0; b < blocks && !failure; ++b) {
    std::vector<T> items;
    {
      std::unique_lock lock(mutex);
      Slot& slot = slots[b % window];
      done.wait(lock, [&] { return slot.ready; });
      items = std::move(slot.items);
      failure = slot.error;
      slot = Slot{};
    }
    if (failure) break;
    try {
      for (T& item : items) consume(item);
    } catch (...) {
      failure = std::current_exception();
      break;
    }
    if (b + window < blocks) spawn(b + window);
  }
  cancelled.store(true);
  arena.execute([&] { group.wait(); });
  if (failure) std::rethrow_exception(failure);
}

}  // namespace roverlab::sweep
