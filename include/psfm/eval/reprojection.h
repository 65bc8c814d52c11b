// Reprojection error: how far the projections of the points fall from the
// observations, in the pixels of the tracks. An observation whose projection is
// not finite (its point on the camera's principal plane, or a non-finite
// point or camera) has infinite error and is counted, never skipped.
#pragma once

#include <vector>

#include "psfm/core/error_stats.h"
#include "psfm/core/lens.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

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
