// The 3D projective transformation (4x4 homography H of P^3) between two
// reconstructions: how a projective reconstruction is compared with ground
// truth, or with another projective reconstruction.
#pragma once

#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm {

struct PointAlignmentOptions {
  // Gauss-Newton/Levenberg-Marquardt iterations on the Euclidean 3D distance
  // after the linear estimate; 0 keeps the linear estimate.
  int max_refinement_iterations = 50;
  // Stop when an accepted step lowers the cost by less than this fraction.
  double relative_cost_tolerance = 1e-14;
};

// H such that dehomogenize(H from_j) ≈ to_j, minimizing Σ_j ||dehomogenize(H
// from_j) - to_j||² (the truth's units): a linear DLT (3 equations per
// correspondence in the 16 entries of H; `from` conditioned in P^3 by
// ProjectiveConditioning3D, `to` by HartleyTransform3D), then refined. Columns
// with a non-finite entry on either side are skipped; at least 5 remaining
// correspondences are needed. H has unit Frobenius norm. Failed when fewer
// points remain or the configuration is degenerate (e.g. 4 of 5 coplanar).
// from and to must have the same number of columns (a UsageError otherwise).
Result<Mat4> AlignPointsProjective(const Points4& from, const Points3& to,
                                   const PointAlignmentOptions& options = {});

// H such that from_i H^{-1} ~ to_i (up to a scale per camera), i.e. the points
// of `from` map to those of `to` by H: linear, from the 11 independent
// equations per camera of to_i H ∥ from_i (each camera scaled to unit norm).
// At least 2 cameras; H has unit Frobenius norm. Failed when degenerate.
Result<Mat4> AlignCamerasProjective(const Cameras& from, const Cameras& to);

// The 4x4 homography H of P^3 with to_j ~ H from_j (homogeneous on both
// sides, points anywhere in P^3): both sets conditioned by
// ProjectiveConditioning3D and scaled to unit norm, then the DLT of the
// equations to_j ∧ H from_j = 0 (6 a point, rank 3). At least 5 points; Failed
// when the configuration does not determine H. H has unit Frobenius norm.
Result<Mat4> EstimateHomography3D(const std::vector<Vec4>& from, const std::vector<Vec4>& to);

}  // namespace psfm
