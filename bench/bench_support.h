// Small helpers the benchmarks share: peak memory and wall time.
#pragma once

#include <sys/resource.h>

#include <chrono>

namespace psfm_bench {

// The process's peak resident memory so far, MiB (Linux reports KiB).
inline double PeakResidentMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

inline double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace psfm_bench
