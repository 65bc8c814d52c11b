// Reprojection error: how far the projections of the points fall from the
// observations, in the pixels of the tracks. An observation whose projection is
// not finite (its point on the camera's principal plane, or a non-finite
// point or camera) has infinite error and is counted, never skipped.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "psfm/core/lens.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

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

// Project(M, P) - observed; NaN when the projection is not finite.
Vec2 ReprojectionResidual(const Observation& observation, const Mat34& M, const Vec4& P);

// ||residual|| of every observation, in the order of tracks.observations();
// +inf where the projection is not finite. One camera per frame, one column
// of points per track.
std::vector<double> ReprojectionErrors(const Tracks& tracks, const Cameras& cameras,
                                       const Points4& points);

// The same with frame f's projections distorted by lenses[f]
// (geometry/radial_distortion.h) before they are compared with the
// observations, which are then as the lens saw them; empty lenses: none.
std::vector<double> ReprojectionErrors(const Tracks& tracks, const Cameras& cameras,
                                       const Points4& points,
                                       const std::vector<RadialDistortion>& lenses);

// The noise per image coordinate, robustly: the median of the finite errors
// (as ReprojectionErrors gives them) / sqrt(2 ln 2), the median of the norm of
// a 2D gaussian of σ per coordinate. 0 when no error is finite.
double RobustNoiseSigma(const std::vector<double>& errors);

// Statistics of errors as ReprojectionErrors gives them (non-finite = invalid).
ErrorStats ComputeStats(const std::vector<double>& errors);

ErrorStats ReprojectionStats(const Tracks& tracks, const Cameras& cameras, const Points4& points);
ErrorStats ReprojectionStats(const Tracks& tracks, const Cameras& cameras, const Points4& points,
                             const std::vector<RadialDistortion>& lenses);

// Mahamud et al.'s protocol (2001, §5): the cameras are re-estimated by linear
// resection (ResectFrames) from the method's points, then the reprojection
// error is measured with them. Observations of tracks whose point is not
// finite count as invalid. Failed when a frame cannot be resected.
Result<ErrorStats> ResectedReprojectionStats(const Tracks& tracks, const Points4& points);

// Test views: each test camera is resected from the reconstructed points seen
// in it, and the error is measured over the test observations. test_tracks
// share the track indexing of the training tracks (points.cols() tracks).
Result<ErrorStats> TestViewStats(const Tracks& test_tracks, const Points4& points);

}  // namespace psfm
