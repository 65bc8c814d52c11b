// Shared by every test: a generator reseeded before each test, paths to the
// bundled and shared data (tests that need shared data skip when it is absent),
// and matchers for the projective ambiguities.
#pragma once

#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm::testing {

// The suite built with -DPSFM_SANITIZE=ON, where code runs 10-50x slower: the
// few tests that sweep a whole data set then take a sample of it (the release
// run covers it all; memory errors do not depend on which files are read).
#ifdef PSFM_TEST_SANITIZED
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif

// Reseeded to a fixed value (PSFM_TEST_SEED overrides) before every test, so
// each test is reproducible on its own and independent of the test order.
std::mt19937_64& Rng();
std::uint64_t TestSeed();

// Whether PSFM_REQUIRE_SHARED_DATA is set (to anything but "" or "0").
bool SharedDataRequired();
// ../shared/data/<relative>, and whether it exists.
std::string SharedDataPath(const std::string& relative);
// A shared set read (any format, detected) and validated with the defaults;
// the status names the file and line of what failed.
Result<Tracks> ReadSharedTracks(const std::string& relative);
// <source>/data/<relative>: the bundled sample.
std::string BundledDataPath(const std::string& relative);
std::string SourcePath(const std::string& relative);
// A fresh empty folder under the test's temporary directory.
std::string TempDir(const std::string& name);
bool PathExists(const std::string& path);

// A random 4x4 projective transformation of bounded condition number:
// U diag(s) Vᵀ of a gaussian matrix with s_i = e^u, u uniform in [−1, 1]
// (condition at most e²). Gaussian matrices alone have a heavy tail of
// ill-conditioned ones, for which no estimator recovers a frame to 1e-9.
Mat4 RandomProjectiveTransform();

// Angle-free comparison of two matrices up to a non-zero scale (sign included):
// || a/|a| - s b/|b| || <= tol for s = ±1.
double DistanceUpToScale(const MatX& a, const MatX& b);

MATCHER_P2(EqualsUpToScale, expected, tolerance, "") {
  const double d = DistanceUpToScale(MatX(arg), MatX(expected));
  *result_listener << "distance up to scale " << d;
  return d <= tolerance;
}

}  // namespace psfm::testing

// Skips the current test when a file of ../shared/data is absent, or fails it
// when the environment says PSFM_REQUIRE_SHARED_DATA=1 (.ci/run does, where
// the data are present): a real-data check that silently stops running, after
// a file was renamed or moved, is a failure there and not a pass.
#define PSFM_REQUIRE_SHARED_DATA(relative)                                        \
  do {                                                                            \
    if (!::psfm::testing::PathExists(::psfm::testing::SharedDataPath(relative))) { \
      if (::psfm::testing::SharedDataRequired()) {                                \
        GTEST_FAIL() << "shared data absent: " << (relative)                      \
                     << " (PSFM_REQUIRE_SHARED_DATA is set)";                     \
      }                                                                           \
      GTEST_SKIP() << "shared data absent: " << (relative);                       \
    }                                                                             \
  } while (false)
