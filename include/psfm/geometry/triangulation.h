// Linear triangulation (homogeneous DLT) of a point from its images in known
// cameras.
#pragma once

#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// The triangulation is degenerate (the rays do not meet in a single point:
// one view, coincident rays, a point on the baseline) when the second smallest
// singular value of the row-normalized system is below this fraction of the
// largest.
inline constexpr double kTriangulationRankTolerance = 1e-9;

// At least 2 views. Each equation x m3 - m1, y m3 - m2 is scaled to unit norm
// before the SVD, so that every view weighs alike whatever the scale of its
// camera and the size of its pixel coordinates. The result has unit norm; its
// sign gives positive depth in most views (ties: w >= 0). Failed when the
// system is degenerate or the input is not finite. cameras and image_points
// must have the same size (a UsageError otherwise).
Result<Vec4> TriangulateLinear(const std::vector<Mat34>& cameras,
                               const std::vector<Vec2>& image_points);

// The same from camera pointers (the incremental and block-wise
// initializations triangulate from the cameras they hold), also giving the
// conditioning σ3/σ1 of the system when `conditioning` is not null: ~0 when
// the rays (nearly) coincide, the measure their checks threshold. False (X
// untouched) where the Result above would be Failed.
bool TriangulateLinear(const std::vector<const Mat34*>& cameras,
                       const std::vector<Vec2>& image_points, Vec4* X, double* conditioning);

// A point for every track (4 x num_tracks); cameras has one camera per frame.
// The columns of tracks that cannot be triangulated (fewer than 2 views, or
// degenerate) are NaN, and their indices go to *failed (cleared first) if given.
Points4 TriangulateTracks(const Tracks& tracks, const Cameras& cameras,
                          std::vector<TrackIndex>* failed = nullptr);

}  // namespace psfm
