#include "psfm/core/parallel.h"

#include <algorithm>
#include <exception>
#include <utility>

namespace psfm {
namespace {
// The k-th of `parts` contiguous ranges of [0, n).
std::pair<std::int64_t, std::int64_t> Range(std::int64_t n, int parts, int k) {
  return {n * k / parts, n * (k + 1) / parts};
}
}  // namespace

ThreadPool::ThreadPool(int num_threads) {
  for (int i = 1; i < num_threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::ParallelFor(std::int64_t n,
                             const std::function<void(std::int64_t, std::int64_t)>& fn) {
  if (n <= 0) return;
  if (workers_.empty()) {
    fn(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    job_size_ = n;
    pending_ = static_cast<int>(workers_.size());
    errors_.assign(workers_.size() + 1, nullptr);
    ++generation_;
  }
  start_.notify_all();
  // The caller's range is guarded like the workers': an exception must not
  // leave the pool before every worker has finished with `fn` (it lives in the
  // caller's frame), nor leave a worker waiting on a job that is gone.
  RunRange(n, 0, fn);
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return pending_ == 0; });
  job_ = nullptr;
  // The first range's exception, whichever thread finished first, so that what
  // the caller sees does not depend on the thread count or the timing.
  for (std::exception_ptr& error : errors_) {
    if (error) std::rethrow_exception(std::exchange(error, nullptr));
  }
}

void ThreadPool::RunRange(std::int64_t n, int index,
                          const std::function<void(std::int64_t, std::int64_t)>& fn) {
  const auto [begin, end] = Range(n, num_threads(), index);
  if (begin >= end) return;
  try {
    fn(begin, end);
  } catch (...) {
    errors_[static_cast<std::size_t>(index)] = std::current_exception();
  }
}

void ThreadPool::WorkerLoop(int index) {
  std::uint64_t seen = 0;
  for (;;) {
    const std::function<void(std::int64_t, std::int64_t)>* job;
    std::int64_t n;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job = job_;
      n = job_size_;
    }
    RunRange(n, index, *job);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }
}

}  // namespace psfm
