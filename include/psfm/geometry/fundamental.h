// The fundamental matrix of two views by the normalized 8-point algorithm
// (Hartley 1997) with the rank-2 constraint, its epipoles, and the canonic
// camera pair it determines.
#pragma once

#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm {

// F with x2ᵀ F x1 = 0 for every correspondence (x1 in the first view, x2 in the
// second), unit Frobenius norm, rank 2. Needs >= 8 correspondences; Failed when
// they do not determine F (fewer, or a degenerate configuration).
Result<Mat3> EstimateFundamental8Point(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2);

// F refined from `start` by Levenberg–Marquardt on the Sampson distances of
// the correspondences (pixels), over rank-2 matrices in the orthonormal
// representation F = U diag(1, s, 0) Vᵀ (U ← U R(ω1), V ← V R(ω2), s ← s + δ:
// 7 parameters, Bartoli's for the two-view motion), with Huber's loss at 3
// robust standard deviations of the start's distances (at least 0.5 px).
// The 8-point algorithm minimizes an algebraic error, then projects to rank
// 2: on nearly affine views that can be far from the best F (frames 0 and 10
// of the 1000-frame video ring, 6° apart, the points in the central 40 % of
// the image: median Sampson distance 7.5 px at 0.5 px noise), which made its
// epipoles and its comparison with a homography meaningless.
// Unit Frobenius norm, rank 2; `start` itself when nothing lowers the cost.
Mat3 RefineFundamentalSampson(const Mat3& start, const std::vector<Vec2>& x1,
                              const std::vector<Vec2>& x2, int max_iterations = 20);

// The F of the smaller median Sampson distance of two refined starts
// (RefineFundamentalSampson): the 8-point F, and the plane-plus-parallax F =
// [e2]x H, H the homography of all the correspondences and e2 the epipole
// that best fits (H x1 × x2)ᵀ e2 = 0 (linear). The 8-point start can lie in
// the basin of a wrong minimum: on that pair it converged to 1.08 px with the
// epipole inside the image, the true one lying far outside (0.34 px from the
// true F); the second start gives 0.34 px.
// Failed when neither start exists (fewer than 8 points, degenerate).
Result<Mat3> EstimateFundamentalSampson(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2);

// Squared Sampson distance of x2ᵀ F x1 = 0 (the first-order geometric
// distance, both images), in the units of the points; infinite when F maps
// the points to nothing.
double SampsonSquared(const Mat3& F, const Vec2& x1, const Vec2& x2);

// Epipole in the first view (F e1 = 0) and in the second (Fᵀ e2 = 0), unit norm.
Vec3 EpipoleInFirstView(const Mat3& F);
Vec3 EpipoleInSecondView(const Mat3& F);

// The canonic camera pair of F (Hartley & Zisserman, Result 9.14; Bartoli §5):
// P1 = [I | 0], P2 = [[e2]x F | e2], with e2 the epipole of the second view.
// Any pair with this F differs from it by a 4 x 4 homography.
void CanonicCameras(const Mat3& F, Mat34* P1, Mat34* P2);

// F of a camera pair (x2ᵀ F x1 = 0): [e2]x P2 P1⁺, e2 = P2 C1, unit norm.
Mat3 FundamentalFromCameras(const Mat34& P1, const Mat34& P2);

// Skew-symmetric [v]x with [v]x w = v x w.
Mat3 CrossProductMatrix(const Vec3& v);

}  // namespace psfm
