// Wall time of a stage, the one way every summary's time_s and every
// record's time_s is measured.
#pragma once

#include <chrono>

namespace psfm {

using SteadyTime = std::chrono::steady_clock::time_point;

inline SteadyTime SteadyNow() { return std::chrono::steady_clock::now(); }

// Seconds from `since` to now.
inline double SecondsSince(SteadyTime since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace psfm
