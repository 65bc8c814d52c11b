// A fixed pool of worker threads for the solvers' independent per-camera and
// per-point steps. Work is split into contiguous ranges; callers keep results
// in per-item slots and reduce them in index order, so every result is the
// same for any number of threads.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace psfm {

// Threads for a Ceres solve. Ceres sums costs and assembles its reduced
// systems in the order its threads finish, so with more than one thread its
// results differ in the last digits from run to run and between thread counts.
// psfm's own parallel steps do not (see ThreadPool). `deterministic` keeps
// Ceres on one thread, so that a result depends on the input and the options
// alone (issue 9; docs/determinism.md).
inline int CeresThreads(int num_threads, bool deterministic) {
  return deterministic ? 1 : num_threads;
}

class ThreadPool {
 public:
  // num_threads <= 1 runs everything on the calling thread.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls fn(begin, end) on disjoint ranges covering [0, n), on all threads
  // (the caller's included), and returns when all are done. An exception
  // thrown by fn (PSFM_CHECK throws) is rethrown here once every range has
  // finished: that of the lowest range when several throw. The pool stays
  // usable.
  void ParallelFor(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& fn);

 private:
  void WorkerLoop(int index);
  // fn on the index-th range, an exception kept in errors_[index].
  void RunRange(std::int64_t n, int index, const std::function<void(std::int64_t, std::int64_t)>& fn);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(std::int64_t, std::int64_t)>* job_ = nullptr;
  std::int64_t job_size_ = 0;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  std::vector<std::exception_ptr> errors_;  // one slot per range of the current job
  bool stop_ = false;
};

}  // namespace psfm
