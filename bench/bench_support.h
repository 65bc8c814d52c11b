// Small helpers the benchmarks share: peak memory, wall time, flag values,
// options made by flags, Ceres' logging.
#pragma once

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>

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

// The integer flags "--name N" of a bench that has no others, each into its
// variable; an argument that is no flag goes to *positional (when given).
// Exits 2 naming an unknown flag, a missing value or a second positional.
inline void ParseIntFlags(int argc, char** argv,
                          std::initializer_list<std::pair<const char*, int*>> flags,
                          std::string* positional = nullptr) {
  bool positional_seen = false;
  for (int i = 1; i < argc; ++i) {
    bool known = false;
    for (const auto& [name, value] : flags) {
      if (std::strcmp(argv[i], name) != 0) continue;
      *value = std::atoi(FlagValue(argc, argv, &i));
      known = true;
      break;
    }
    if (known) continue;
    if (positional != nullptr && !positional_seen && std::strncmp(argv[i], "--", 2) != 0) {
      *positional = argv[i];
      positional_seen = true;
      continue;
    }
    std::fprintf(stderr, "unknown argument %s\n", argv[i]);
    std::exit(2);
  }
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
