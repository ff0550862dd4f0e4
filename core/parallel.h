#ifndef HOSMID_CORE_PARALLEL_H_
#define HOSMID_CORE_PARALLEL_H_

// Independent tasks on the machine's cores (docs/architecture.md, "Threads"). Each task
// writes only its own result, so the results are those of one thread, bit for bit,
// whatever the number of threads: the callers' tests compare both.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace hosmid {

/// How deep the calling thread is in ParallelFor tasks (0: not in one).
inline int& ParallelDepth() {
  thread_local int depth = 0;
  return depth;
}

/// The number of threads parallel work uses: 1 inside a ParallelFor task (the outer level
/// has the cores; Ceres' threads count too), else the environment variable HOSMID_THREADS
/// (≥ 1) if set, else the hardware's concurrency (at least 1).
inline int WorkerThreads() {
  if (ParallelDepth() > 0) return 1;
  if (const char* v = std::getenv("HOSMID_THREADS"); v != nullptr && *v != '\0') {
    try {
      const int n = std::stoi(v);
      if (n >= 1) return n;
    } catch (const std::exception&) {
    }
  }
  return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
}

/// Calls task(i) for i = 0 … n−1, on up to WorkerThreads() threads (the calling thread
/// one of them), each index exactly once; returns when all are done. Nested calls run
/// their tasks on the thread that calls them. The first exception
/// a task throws is rethrown here (the other tasks still run to their end).
template <typename Task>
void ParallelFor(std::size_t n, const Task& task) {
  const std::size_t threads = std::min<std::size_t>(n, static_cast<std::size_t>(WorkerThreads()));
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) task(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    ++ParallelDepth();
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        task(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
    --ParallelDepth();
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace hosmid

#endif  // HOSMID_CORE_PARALLEL_H_
