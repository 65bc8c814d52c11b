// Error statistics: the vocabulary in which every stage reports how far its
// projections fall from the observations (computed in eval/reprojection.h).
// An error that is not finite counts as invalid, never skipped.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace psfm {

struct ErrorStats {
  std::int64_t count = 0;    // observations measured
  std::int64_t invalid = 0;  // of them, with a projection that is not finite
  // All infinite when invalid > 0; all NaN when count == 0.
  double mean_px = std::numeric_limits<double>::quiet_NaN();
  double max_px = std::numeric_limits<double>::quiet_NaN();
  double rms_px = std::numeric_limits<double>::quiet_NaN();  // sqrt(Σ e² / p)
  // sqrt(Σ ||r||² / (2 p)), the per-coordinate RMS reported by Hong et al. 2016.
  double normalized_cost_px = std::numeric_limits<double>::quiet_NaN();
  double sum_squared_px2 = std::numeric_limits<double>::quiet_NaN();  // Σ ||r||²

  bool valid() const { return count > 0 && invalid == 0; }
};

// The noise per image coordinate, robustly: the median of the finite errors
// (as eval/reprojection.h's ReprojectionErrors gives them) / sqrt(2 ln 2),
// the median of the norm of a 2D gaussian of σ per coordinate. 0 when no
// error is finite.
double RobustNoiseSigma(const std::vector<double>& errors);

// Statistics of errors as ReprojectionErrors gives them (non-finite = invalid).
ErrorStats ComputeStats(const std::vector<double>& errors);

}  // namespace psfm
