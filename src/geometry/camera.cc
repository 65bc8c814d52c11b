#include "psfm/geometry/camera.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace psfm {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

Vec2 Project(const Mat34& M, const Vec4& P) {
  const Vec3 x = M * P;
  if (x(2) == 0.0) return Vec2(kNaN, kNaN);
  return x.head<2>() / x(2);
}

Vec2 Project(const Mat34& M, const Vec3& X) { return Project(M, Homogeneous(X)); }

double ProjectiveDepth(const Mat34& M, const Vec4& P) { return M.row(2).dot(P); }

Vec4 CameraCenter(const Mat34& M) {
  // C_i = (-1)^i det(M without column i): M C = 0 by Laplace expansion of the
  // 4x4 matrix [m_k; M], which has a repeated row.
  Vec4 C;
  for (int i = 0; i < 4; ++i) {
    Mat3 minor;
    for (int c = 0, k = 0; c < 4; ++c) {
      if (c != i) minor.col(k++) = M.col(c);
    }
    C(i) = ((i % 2 == 0) ? 1.0 : -1.0) * minor.determinant();
  }
  double norm = C.norm();
  // Hadamard: |minor| <= the product of the row norms. Minors that small
  // relative to it are rounding noise of a rank-deficient M.
  const double scale = M.row(0).norm() * M.row(1).norm() * M.row(2).norm();
  if (!(norm > 1e-12 * scale) || !std::isfinite(norm)) {
    Mat4 padded = Mat4::Zero();
    padded.topRows<3>() = M;
    Eigen::JacobiSVD<Mat4> svd(padded, Eigen::ComputeFullV);
    C = svd.matrixV().col(3);
    norm = C.norm();
  }
  C /= norm;
  if (C(3) < 0.0) C = -C;
  return C;
}

Mat34 NormalizedCamera(const Mat34& M) {
  const double norm = M.norm();
  if (norm == 0.0) return M;
  return M / norm;
}

Vec4 Homogeneous(const Vec3& X) { return Vec4(X(0), X(1), X(2), 1.0); }

Vec3 Dehomogenize(const Vec4& P) {
  if (P(3) == 0.0) return Vec3::Constant(kNaN);
  return P.head<3>() / P(3);
}

Points4 HomogeneousPoints(const Points3& X) {
  Points4 P(4, X.cols());
  P.topRows<3>() = X;
  P.row(3).setOnes();
  return P;
}

Points3 DehomogenizePoints(const Points4& P) {
  Points3 X(3, P.cols());
  for (Eigen::Index j = 0; j < P.cols(); ++j) X.col(j) = Dehomogenize(P.col(j));
  return X;
}

bool AllFinite(const Vec4& P) { return P.allFinite(); }
bool AllFinite(const Mat34& M) { return M.allFinite(); }

}  // namespace psfm
