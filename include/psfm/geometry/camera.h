// The projective pinhole camera: a 3x4 matrix M mapping a homogeneous point P
// (Vec4, or [X; 1]) to the homogeneous image point M P. Pixels: x = column,
// y = row. Nothing here assumes a calibrated or even finite camera.
#pragma once

#include "psfm/core/types.h"

namespace psfm {

// The image point of P: (m1·P, m2·P) / m3·P; both coordinates NaN when m3·P is
// exactly 0 (P on the camera's principal plane projects to infinity).
Vec2 Project(const Mat34& M, const Vec4& P);
Vec2 Project(const Mat34& M, const Vec3& X);

// m3·P: the projective depth of P, up to the (arbitrary) scales of M and P.
double ProjectiveDepth(const Mat34& M, const Vec4& P);

// The right kernel of M (M C = 0), unit norm, the sign chosen so that the last
// coordinate is >= 0. Computed from the 3x3 minors, which are exact for a
// rank-3 M; falls back to the smallest right singular vector when every minor
// vanishes, relative to the product of the row norms (rank < 3, where the
// kernel is not unique).
Vec4 CameraCenter(const Mat34& M);

// M scaled to unit Frobenius norm; the zero matrix is returned unchanged.
Mat34 NormalizedCamera(const Mat34& M);

// [X; 1], and its inverse X = P.head<3>() / P.w() (NaN when w is 0).
Vec4 Homogeneous(const Vec3& X);
Vec3 Dehomogenize(const Vec4& P);

// Column by column: [X_j; 1], and X_j = P_j.head<3>() / w_j (NaN where w_j = 0).
Points4 HomogeneousPoints(const Points3& X);
Points3 DehomogenizePoints(const Points4& P);

// Whether every entry is finite.
bool AllFinite(const Vec4& P);
bool AllFinite(const Mat34& M);

}  // namespace psfm
