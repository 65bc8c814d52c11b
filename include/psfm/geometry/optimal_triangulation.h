// Optimal two-view triangulation (Hartley & Sturm 1997; Hartley & Zisserman,
// Multiple View Geometry, 2nd ed., Algorithm 12.1): the pair of image points
// x̂1, x̂2 that satisfies the epipolar constraint x̂2ᵀ F x̂1 = 0 exactly and is
// closest to the measured pair in the sum of squared pixel distances, found
// in closed form as the best root of a degree-6 polynomial over the pencil of
// epipolar lines. Triangulating the corrected pair is then exact, and the
// point is the maximum-likelihood one under isotropic Gaussian image noise —
// in any projective frame, unlike the linear (DLT) triangulation, whose
// algebraic error depends on the frame.
#pragma once

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm {

struct CorrectedCorrespondence {
  Vec2 x1, x2;          // on a pair of corresponding epipolar lines
  double squared_error;  // |x̂1 − x1|² + |x̂2 − x2|², pixels²
};

// F with x2ᵀ F x1 = 0 (rank 2). Failed when the input is not finite, F is
// not of rank 2, or the correspondence cannot be corrected (a measured point
// at its epipole, where every epipolar line passes).
Result<CorrectedCorrespondence> CorrectCorrespondence(const Mat3& F, const Vec2& x1, const Vec2& x2);

// The corrected pair, then linear triangulation of it with the two cameras
// (which must be consistent with F, e.g. the canonic pair). Unit norm.
Result<Vec4> TriangulateOptimalTwoView(const Mat3& F, const Mat34& P1, const Mat34& P2,
                                       const Vec2& x1, const Vec2& x2);

}  // namespace psfm
