// Draws for the synthetic scenes that do not depend on the standard library's
// distributions: std::mt19937_64 is fully specified by the standard, and the
// maps from its bits to numbers are psfm's own, so a seed gives the same scene
// everywhere (up to the last bit of libm's log, sqrt, cos and sin).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "psfm/core/types.h"

namespace psfm::synthetic_internal {

// SplitMix64's finalizer: decorrelates the seeds of the streams of one scene.
inline std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The independent streams of a scene.
enum class Stream : std::uint64_t { kGeometry = 1, kTestGeometry = 2, kNoise = 3, kTestNoise = 4, kOutliers = 5 };

class SceneRandom {
 public:
  SceneRandom(std::uint64_t seed, Stream stream)
      : engine_(MixSeed(seed, static_cast<std::uint64_t>(stream))) {}

  // [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // (0, 1]: safe under log.
  double UniformPositive() { return static_cast<double>((engine_() >> 11) + 1) * 0x1.0p-53; }
  // Standard normal, Box-Muller (both values of a pair used).
  double Gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(UniformPositive()));
    const double theta = 2.0 * kPi * Uniform();
    spare_ = r * std::sin(theta);
    has_spare_ = true;
    return r * std::cos(theta);
  }

  // Uniform on the unit sphere.
  Vec3 UnitVector() {
    while (true) {
      const Vec3 v(Gaussian(), Gaussian(), Gaussian());
      const double n = v.norm();
      if (n > 1e-12) return v / n;
    }
  }
  // Uniform in the ball of the given radius around the origin.
  Vec3 InBall(double radius) { return UnitVector() * (radius * std::cbrt(Uniform())); }

  static constexpr double kPi = 3.14159265358979323846;

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace psfm::synthetic_internal
