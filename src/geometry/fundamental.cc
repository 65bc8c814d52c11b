#include "psfm/geometry/fundamental.h"

#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "psfm/geometry/normalization.h"
#include "psfm/linalg/svd.h"

namespace psfm {

Result<Mat3> EstimateFundamental8Point(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2) {
  PSFM_CHECK_MSG(x1.size() == x2.size(), x1.size() << " vs " << x2.size() << " points");
  const std::size_t n = x1.size();
  if (n < 8) {
    return Status::Failed("the 8-point algorithm needs at least 8 correspondences, got " +
                          std::to_string(n));
  }
  const Mat3 T1 = HartleyTransform2D(x1), T2 = HartleyTransform2D(x2);
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(n, 9);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 a = T1 * x1[k].homogeneous(), b = T2 * x2[k].homogeneous();
    // Row of b ᵀ F a = 0 in the row-major entries of F.
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(static_cast<Eigen::Index>(k), 3 * r + c) = b(r) * a(c);
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const VecX& s = svd.singular_values;
  // The null space must be one-dimensional: s(7) is the second-smallest
  // singular value (the smallest of all with exactly 8 points, whose null
  // space is then the 9th column of the full V).
  if (s(7) <= 1e-12 * s(0)) {
    return Status::Failed("degenerate correspondences: they do not determine F (points on a "
                          "plane or a critical surface, or repeated)");
  }
  const Eigen::Matrix<double, 9, 1> f = svd.V.col(8);
  Mat3 F;
  F << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  // Nearest rank-2 matrix.
  Eigen::JacobiSVD<Mat3> svd3(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 d = svd3.singularValues();
  d(2) = 0.0;
  F = svd3.matrixU() * d.asDiagonal() * svd3.matrixV().transpose();
  F = T2.transpose() * F * T1;
  return Mat3(F / F.norm());
}

double SampsonSquared(const Mat3& F, const Vec2& x1, const Vec2& x2) {
  const Vec3 a = x1.homogeneous(), b = x2.homogeneous();
  const Vec3 Fa = F * a, Ftb = F.transpose() * b;
  const double e = b.dot(Fa);
  const double d = Fa(0) * Fa(0) + Fa(1) * Fa(1) + Ftb(0) * Ftb(0) + Ftb(1) * Ftb(1);
  if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
  return e * e / d;
}

Vec3 EpipoleInFirstView(const Mat3& F) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullV);
  return svd.matrixV().col(2);
}

Vec3 EpipoleInSecondView(const Mat3& F) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU);
  return svd.matrixU().col(2);
}

Mat3 CrossProductMatrix(const Vec3& v) {
  Mat3 m;
  m << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return m;
}

void CanonicCameras(const Mat3& F, Mat34* P1, Mat34* P2) {
  PSFM_CHECK(P1 != nullptr && P2 != nullptr);
  const Vec3 e2 = EpipoleInSecondView(F);
  *P1 = Mat34::Zero();
  P1->leftCols<3>().setIdentity();
  P2->leftCols<3>() = CrossProductMatrix(e2) * F;
  P2->col(3) = e2;
}

Mat3 FundamentalFromCameras(const Mat34& P1, const Mat34& P2) {
  const Svd svd = ComputeSvd(P1, Eigen::ComputeFullV);
  const Vec4 C1 = svd.V.col(3);
  const Eigen::Matrix<double, 4, 3> pinv =
      P1.transpose() * (P1 * P1.transpose()).inverse();
  const Mat3 F = CrossProductMatrix(P2 * C1) * P2 * pinv;
  return F / F.norm();
}

}  // namespace psfm
