#include "psfm/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "psfm/core/check.h"

namespace psfm {
namespace {

TEST(ThreadPool, CoversTheRangeOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    std::vector<int> hits(1000, 0);
    pool.ParallelFor(1000, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) ++hits[static_cast<std::size_t>(i)];
    });
    for (int h : hits) ASSERT_EQ(h, 1) << threads << " threads";
  }
}

// PSFM_CHECK throws; before, a throwing worker ended the process
// (std::terminate) and a throwing caller left the workers running on a
// function that was gone.
TEST(ThreadPool, AnExceptionReachesTheCallerAfterEveryRangeFinished) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    for (int thrower = 0; thrower < threads; ++thrower) {
      std::atomic<int> finished{0};
      const std::int64_t n = 4 * threads;
      try {
        pool.ParallelFor(n, [&](std::int64_t begin, std::int64_t) {
          if (begin / 4 == thrower) PSFM_CHECK_MSG(false, "range " << begin / 4);
          ++finished;
        });
        ADD_FAILURE() << "no exception with " << threads << " threads";
      } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("range " + std::to_string(thrower)), std::string::npos)
            << e.what();
      }
      EXPECT_EQ(finished.load(), threads - 1) << threads << " threads, thrower " << thrower;
    }
    // Still usable afterwards.
    std::atomic<std::int64_t> sum{0};
    pool.ParallelFor(100, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) sum += i;
    });
    EXPECT_EQ(sum.load(), 4950);
  }
}

// When several ranges throw, the caller sees the lowest range's exception,
// whatever the timing.
TEST(ThreadPool, SeveralThrowersGiveTheFirstRangesException) {
  ThreadPool pool(4);
  for (int repeat = 0; repeat < 50; ++repeat) {
    try {
      pool.ParallelFor(4, [&](std::int64_t begin, std::int64_t) {
        if (begin >= 1) throw std::runtime_error("range " + std::to_string(begin));
      });
      ADD_FAILURE();
    } catch (const std::runtime_error& e) {
      ASSERT_STREQ(e.what(), "range 1");
    }
  }
}

}  // namespace
}  // namespace psfm
