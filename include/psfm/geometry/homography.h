// The homography of the plane between two views, x2 ~ H x1: what relates all
// the images of a planar scene, or of any scene seen from one centre (pure
// rotation), by the normalized DLT; and its transfer error.
#pragma once

#include <vector>

#include "psfm/core/types.h"

namespace psfm {

// Normalized DLT (both point sets Hartley-conditioned). At least 4 points;
// false when they do not determine H. H has unit Frobenius norm.
bool EstimateHomography2D(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2, Mat3* H);

// |x2 - π(H x1)|², infinite when H x1 is at infinity or not finite.
double TransferSquared(const Mat3& H, const Vec2& x1, const Vec2& x2);

}  // namespace psfm
