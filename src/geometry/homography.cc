#include "psfm/geometry/homography.h"

#include <cmath>
#include <limits>

#include "psfm/core/check.h"
#include "psfm/geometry/normalization.h"
#include "psfm/linalg/svd.h"

namespace psfm {

bool EstimateHomography2D(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2, Mat3* H) {
  PSFM_CHECK(x1.size() == x2.size());
  const std::size_t n = x1.size();
  if (n < 4) return false;
  const Mat3 T1 = HartleyTransform2D(x1), T2 = HartleyTransform2D(x2);
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(2 * static_cast<Eigen::Index>(n), 9);
  A.setZero();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 a = T1 * x1[k].homogeneous();
    const Vec3 b = T2 * x2[k].homogeneous();
    const Eigen::Index r = 2 * static_cast<Eigen::Index>(k);
    // b × (H a) = 0, first two rows (b_w = 1).
    A.block<1, 3>(r, 3) = -b(2) * a.transpose();
    A.block<1, 3>(r, 6) = b(1) * a.transpose();
    A.block<1, 3>(r + 1, 0) = b(2) * a.transpose();
    A.block<1, 3>(r + 1, 6) = -b(0) * a.transpose();
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& s = svd.singular_values;
  if (!(s(7) > 1e-12 * s(0))) return false;
  const Eigen::Matrix<double, 9, 1> h = svd.V.col(8);
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Mat3 T2_inverse = Mat3::Identity();
  T2_inverse(0, 0) = T2_inverse(1, 1) = 1.0 / T2(0, 0);
  T2_inverse.block<2, 1>(0, 2) = -T2.block<2, 1>(0, 2) / T2(0, 0);
  *H = T2_inverse * Hn * T1;
  const double norm = H->norm();
  if (!(norm > 0.0) || !H->allFinite()) return false;
  *H /= norm;
  return true;
}

double TransferSquared(const Mat3& H, const Vec2& x1, const Vec2& x2) {
  const Vec3 y = H * x1.homogeneous();
  if (y(2) == 0.0) return std::numeric_limits<double>::infinity();
  const double d = (y.head<2>() / y(2) - x2).squaredNorm();
  return std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
}

}  // namespace psfm
