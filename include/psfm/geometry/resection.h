// Linear camera resection (the DLT): the camera M that best explains image
// points x_j ~ M P_j of known points P_j, in the algebraic sense, after
// conditioning both sides (docs/geometry.md).
#pragma once

#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// The smallest singular value of the DLT system (after conditioning) must be
// isolated: the configuration is degenerate when the second smallest is below
// this fraction of the largest (the camera is then not unique).
inline constexpr double kResectionRankTolerance = 1e-9;

// At least 6 correspondences, points anywhere in P^3 (w = 0 allowed). The
// result has unit Frobenius norm; its sign makes most points have positive
// depth m3·P_j (with P_j as given). Failed on fewer than 6 correspondences,
// non-finite input, coplanar points, or a DLT system of rank below 11.
// image_points and points must have the same size (a UsageError otherwise).
Result<Mat34> ResectLinear(const std::vector<Vec2>& image_points, const std::vector<Vec4>& points);

// A camera for every frame, from the points of the tracks it sees; columns of
// `points` (one per track) with a non-finite entry are skipped. Failed, naming
// the frame, when a frame cannot be resected.
Result<Cameras> ResectFrames(const Tracks& tracks, const Points4& points);

}  // namespace psfm
