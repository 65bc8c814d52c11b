// Small helpers the benchmarks share: peak memory, wall time, flag values,
// options made by flags, Ceres' logging.
#pragma once

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <glog/logging.h>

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

// The value after the flag argv[*i] (advancing *i past it); exits with a
// message naming the flag when there is none.
inline const char* FlagValue(int argc, char** argv, int* i) {
  if (*i + 1 >= argc) {
    std::fprintf(stderr, "%s needs a value\n", argv[*i]);
    std::exit(2);
  }
  return argv[++*i];
}

// Options the flags set, checked: exits 2 with "what: why" when they are not
// valid, rather than let the library's usage error abort the run.
template <typename Options>
void RequireValid(const Options& options, const char* what) {
  std::string why;
  if (options.Check(&why)) return;
  std::fprintf(stderr, "%s: %s\n", what, why.c_str());
  std::exit(2);
}

// Ceres' per-step warnings are not results: only its errors are printed.
inline void QuietCeresLogging(const char* argv0) {
  google::InitGoogleLogging(argv0);
  FLAGS_minloglevel = google::GLOG_ERROR;
}

}  // namespace psfm_bench
