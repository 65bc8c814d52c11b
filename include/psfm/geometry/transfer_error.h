// The geometric error of a projective map of space points: a camera (3×4,
// into the image) or a space homography (4×4, into space), as the small
// Levenberg–Marquardt refinements of resection and alignment measure it.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "psfm/core/types.h"

namespace psfm {

// Σ_j ||dehomogenize(H p_j) − q_j||², H of D + 1 rows; +inf when some point
// maps to infinity (last coordinate exactly 0) or the sum is not finite.
template <int D>
double SumSquaredTransferError(const Eigen::Matrix<double, D + 1, 4>& H,
                               const std::vector<Vec4>& p,
                               const std::vector<Eigen::Matrix<double, D, 1>>& q) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  double cost = 0.0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const Eigen::Matrix<double, D + 1, 1> y = H * p[j];
    if (y(D) == 0.0) return kInfinity;
    cost += (y.template head<D>() / y(D) - q[j]).squaredNorm();
  }
  return std::isfinite(cost) ? cost : kInfinity;
}

}  // namespace psfm
