#include "psfm/ba/ortho_manifolds.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Ceres hands parameter blocks as raw row-major arrays (conventions.md).
using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;

Mat34 ReadCamera(const double* x) { return Eigen::Map<const RowMajor34>(x); }
void WriteCamera(const Mat34& M, double* x) {
  Eigen::Map<RowMajor34> out(x);
  out = M;
}

// Column `k` of a row-major AmbientSize x tangent_size Jacobian.
void WriteJacobianColumn(const Mat34& dM, int k, int tangent_size, double* jacobian) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) jacobian[(4 * r + c) * tangent_size + k] = dM(r, c);
  }
}

Vec12 RowMajorVector(const Mat34& M) {
  Vec12 m;
  WriteCamera(M, m.data());
  return m;
}

Mat3 Skew(const Vec3& w) {
  Mat3 K;
  K << 0, -w(2), w(1),  //
      w(2), 0, -w(0),   //
      -w(1), w(0), 0;
  return K;
}

// exp([w]x) by Rodrigues; (1 - cos t) is written as 2 sin²(t/2) so that small
// angles lose no digits, and the series takes over where t² itself would.
Mat3 ExpSO3(const Vec3& w) {
  const double t2 = w.squaredNorm();
  double a, b;
  if (t2 < 1e-8) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    const double h = std::sin(0.5 * t);
    a = std::sin(t) / t;
    b = 2.0 * h * h / t2;
  }
  const Mat3 K = Skew(w);
  return Mat3::Identity() + a * K + b * K * K;
}

// The rotation vector of R, through the quaternion, which stays accurate both
// near the identity and near half turns (where the trace formula does not).
Vec3 LogSO3(const Mat3& R) {
  Eigen::Quaterniond q(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n == 0.0) return Vec3::Zero();
  return q.vec() * (2.0 * std::atan2(n, q.w()) / n);
}

// The rotation vector, orthogonal to e1, of the shortest rotation taking e1 to
// the unit vector p; for p = -e1 a half turn about e3.
Vec3 RotationVectorTakingE1To(const Vec3& p) {
  const Vec3 axis(0.0, -p(2), p(1));  // e1 x p
  const double sn = axis.norm();
  if (sn == 0.0) return p(0) >= 0.0 ? Vec3::Zero() : Vec3(0.0, 0.0, kPi);
  return axis * (std::atan2(sn, p(0)) / sn);
}

Mat3 RotationAboutE1(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Mat3 R;
  R << 1, 0, 0,  //
      0, c, -s,  //
      0, s, c;
  return R;
}

// The test of the sign rules (negate a pair (u_k, v_k) when v_k's entry of
// largest magnitude is negative) that make the representation, and hence the
// chart, a function of the camera rather than of the SVD's sign choices.
bool LargestEntryIsNegative(const Vec3& v) {
  Eigen::Index i;
  v.cwiseAbs().maxCoeff(&i);
  return v(i) < 0.0;
}

// σ_max of [a b; 0 d].
double LargestSingularValueUpperTriangular(double a, double b, double d) {
  return 0.5 * (std::hypot(a + d, b) + std::hypot(a - d, b));
}

// Two views, in the frame of U and V: A = U N(w) Vᵀ with
// N(w) = e2 e1ᵀ − e1 wᵀ, w = (0, σ, y) — the camera itself is N(0, σ, 0).
Mat3 TwoViewMiddle(double sigma_coefficient, double tilt) {
  Mat3 N = Mat3::Zero();
  N(1, 0) = 1.0;
  N(0, 1) = -sigma_coefficient;
  N(0, 2) = -tilt;
  return N;
}

// Solves [J C] Z = I and returns the first rows of Z: the left inverse of J
// that vanishes on the directions C along which Minus is constant. Complete
// orthogonal decomposition, so that at the singular points (see the header)
// the answer is the pseudo-inverse instead of infinities.
template <int kTangent>
void LeftInverseAlong(const Eigen::Matrix<double, 12, kTangent>& J,
                      const Eigen::Matrix<double, 12, 12 - kTangent>& C, double* jacobian) {
  Mat12 Z;
  Z << J, C;
  const Mat12 Zinv = Z.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::Map<Eigen::Matrix<double, kTangent, 12, Eigen::RowMajor>> out(jacobian);
  out = Zinv.topRows<kTangent>();
}

template <int kTangent>
Eigen::Matrix<double, 12, kTangent> ReadJacobian(const double* jacobian) {
  return Eigen::Map<const Eigen::Matrix<double, 12, kTangent, Eigen::RowMajor>>(jacobian);
}

}  // namespace

// ---- representations ------------------------------------------------------

Mat34 OrthoTwoViewCamera(const OrthoTwoViewParameters& p) {
  Mat34 M;
  M.leftCols<3>() = p.U * TwoViewMiddle(p.sigma, 0.0) * p.V.transpose();
  M.col(3) = p.U.col(2);
  return M;
}

Mat34 OrthoViewCamera(const OrthoViewParameters& p) {
  Mat34 M;
  M.leftCols<3>() = p.U * Vec3(1.0, p.sigma1, p.sigma2).asDiagonal() * p.V.transpose();
  M.col(3) = p.s;
  return M;
}

bool DecomposeOrthoTwoView(const Mat34& M, OrthoTwoViewParameters* p) {
  PSFM_CHECK(p != nullptr);
  if (!M.allFinite()) return false;
  const Mat3 A = M.leftCols<3>();
  const double nb = M.col(3).norm();
  if (!(nb > 0.0)) return false;
  const Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double s1 = svd.singularValues()(0);
  if (!(s1 > 0.0)) return false;
  // The singular pair of value 1 is (u2, v1); u3 is b itself rather than a
  // singular vector, so that its sign is b's and a rank-1 A (σ = 0, where the
  // SVD's second and third left vectors are arbitrary) is no special case.
  Vec3 u2 = svd.matrixU().col(0);
  Vec3 v1 = svd.matrixV().col(0);
  if (LargestEntryIsNegative(v1)) {
    u2 = -u2;
    v1 = -v1;
  }
  Vec3 u3 = M.col(3) / nb;
  u3 -= u3.dot(u2) * u2;
  if (!(u3.norm() > 1e-12)) return false;  // b along the range of A: not a camera of the set
  u3.normalize();
  const Vec3 u1 = u2.cross(u3);
  // u1ᵀA = −σ v2ᵀ on the set.
  Vec3 w = -(A.transpose() * u1) / s1;
  w -= w.dot(v1) * v1;
  const double sigma = w.norm();
  Vec3 v2 = svd.matrixV().col(1);
  if (sigma > 0.0) v2 = w / sigma;
  p->U.col(0) = u1;
  p->U.col(1) = u2;
  p->U.col(2) = u3;
  p->V.col(0) = v1;
  p->V.col(1) = v2;
  p->V.col(2) = v1.cross(v2);
  p->sigma = sigma;
  return true;
}

bool DecomposeOrthoView(const Mat34& M, OrthoViewParameters* p) {
  PSFM_CHECK(p != nullptr);
  if (!M.allFinite()) return false;
  const Mat3 H = M.leftCols<3>();
  const Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 S = svd.singularValues();
  if (!(S(0) > 0.0)) return false;
  Mat3 U = svd.matrixU(), V = svd.matrixV();
  double sigma2 = S(2) / S(0);
  // det V = +1 by flipping the third pair (H unchanged); then det U = +1 by
  // flipping u3 alone and moving the sign into σ2, which thereby carries the
  // sign of det H.
  if (V.determinant() < 0.0) {
    V.col(2) = -V.col(2);
    U.col(2) = -U.col(2);
  }
  if (U.determinant() < 0.0) {
    U.col(2) = -U.col(2);
    sigma2 = -sigma2;
  }
  // Flipping two pairs at once keeps both determinants.
  if (LargestEntryIsNegative(V.col(0))) {
    U.col(0) = -U.col(0), V.col(0) = -V.col(0);
    U.col(2) = -U.col(2), V.col(2) = -V.col(2);
  }
  if (LargestEntryIsNegative(V.col(1))) {
    U.col(1) = -U.col(1), V.col(1) = -V.col(1);
    U.col(2) = -U.col(2), V.col(2) = -V.col(2);
  }
  p->U = U;
  p->V = V;
  p->sigma1 = S(1) / S(0);
  p->sigma2 = sigma2;
  p->s = M.col(3) / S(0);
  return true;
}

// ---- two views --------------------------------------------------------------

bool OrthoTwoViewManifold::Plus(const double* x, const double* delta,
                                double* x_plus_delta) const {
  OrthoTwoViewParameters p;
  if (!DecomposeOrthoTwoView(ReadCamera(x), &p)) return false;
  const Mat3 U = p.U * ExpSO3(Vec3(delta[0], delta[1], delta[2]));
  const Mat3 V = p.V * ExpSO3(Vec3(0.0, delta[4], delta[5]));
  const double sigma_coefficient = p.sigma + delta[6];
  const double tilt = delta[3];
  Mat34 M;
  M.leftCols<3>() = U * TwoViewMiddle(sigma_coefficient, tilt) * V.transpose();
  M.col(3) = U.col(2);
  // The swap rule: past 1 the σ-pair is the larger one, and dividing A (not b)
  // by it brings the camera back to σ_max(A) = 1. The pair then reads back as
  // σ ← 1/σ with the roles of (u1, v2) and (u2, v1) exchanged.
  const double larger = std::hypot(sigma_coefficient, tilt);
  if (larger > 1.0) M.leftCols<3>() /= larger;
  if (!M.allFinite()) return false;
  WriteCamera(M, x_plus_delta);
  return true;
}

bool OrthoTwoViewManifold::PlusJacobian(const double* x, double* jacobian) const {
  OrthoTwoViewParameters p;
  if (!DecomposeOrthoTwoView(ReadCamera(x), &p)) return false;
  const Mat3& U = p.U;
  const Mat3& V = p.V;
  const Mat3 N = TwoViewMiddle(p.sigma, 0.0);
  const Mat3 I = Mat3::Identity();
  for (int k = 0; k < 3; ++k) {
    // U ← U (I + [e_k]x): A moves by U [e_k]x N Vᵀ, b = u3 by U (e_k x e3).
    Mat34 dM;
    dM.leftCols<3>() = U * Skew(I.col(k)) * N * V.transpose();
    dM.col(3) = U * I.col(k).cross(I.col(2));
    WriteJacobianColumn(dM, k, 7, jacobian);
  }
  Mat34 dM = Mat34::Zero();
  dM.leftCols<3>() = -U.col(0) * V.col(2).transpose();  // tilt: σ v2 += y1 v3
  WriteJacobianColumn(dM, 3, 7, jacobian);
  for (int k = 1; k < 3; ++k) {
    dM.leftCols<3>() = -U * N * Skew(I.col(k)) * V.transpose();  // V ← V (I + [e_k]x)
    WriteJacobianColumn(dM, 3 + k, 7, jacobian);
  }
  dM.leftCols<3>() = -U.col(0) * V.col(1).transpose();
  WriteJacobianColumn(dM, 6, 7, jacobian);
  return true;
}

bool OrthoTwoViewManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  OrthoTwoViewParameters p;
  if (!DecomposeOrthoTwoView(ReadCamera(x), &p)) return false;
  const Mat34 My = ReadCamera(y);
  if (!My.allFinite()) return false;
  // Onto the set first, along directions Minus ignores (MinusJacobian):
  // b to unit norm, A to bᵀA = 0, then A to σ_max(A) = 1.
  const double nb = My.col(3).norm();
  if (!(nb > 0.0)) return false;
  const Vec3 b = My.col(3) / nb;
  Mat3 A = My.leftCols<3>();
  A -= b * (b.transpose() * A);
  const double smax = A.jacobiSvd().singularValues()(0);
  if (!(smax > 0.0)) return false;
  A /= smax;

  // In the frame of x the chart is G = R(x) N(w) R(y')ᵀ / c, g = R(x) e3.
  const Mat3 G = p.U.transpose() * A * p.V;
  const Vec3 g = p.U.transpose() * b;
  const Eigen::JacobiSVD<Mat3> svd(G, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // The pair that plays (u2, v1) is the one closest to (e2, e1), which after a
  // swap is not the larger one.
  int k = 0;
  if (std::abs(svd.matrixU()(1, 1)) + std::abs(svd.matrixV()(0, 1)) >
      std::abs(svd.matrixU()(1, 0)) + std::abs(svd.matrixV()(0, 0))) {
    k = 1;
  }
  Vec3 left = svd.matrixU().col(k), right = svd.matrixV().col(k);
  if (left(1) + right(0) < 0.0) {
    left = -left;
    right = -right;
  }
  const double value = svd.singularValues()(k);
  if (!(value > 0.0)) return false;
  Vec3 r2 = left - left.dot(g) * g;
  if (!(r2.norm() > 0.0)) return false;
  r2.normalize();
  Mat3 Rx;
  Rx.col(1) = r2;
  Rx.col(2) = g;
  Rx.col(0) = r2.cross(g);
  const Vec3 xv = LogSO3(Rx);
  const Vec3 yv = RotationVectorTakingE1To(right);
  const Mat3 Ry = ExpSO3(yv);
  // The first row of N(w) is −wᵀ.
  const Vec3 w = -(Ry.transpose() * G.transpose() * Rx.col(0)) / value;
  y_minus_x[0] = xv(0);
  y_minus_x[1] = xv(1);
  y_minus_x[2] = xv(2);
  y_minus_x[3] = w(2);
  y_minus_x[4] = yv(1);
  y_minus_x[5] = yv(2);
  y_minus_x[6] = w(1) - p.sigma;
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(y_minus_x[i])) return false;
  }
  return true;
}

bool OrthoTwoViewManifold::MinusJacobian(const double* x, double* jacobian) const {
  double plus_jacobian[12 * 7];
  if (!PlusJacobian(x, plus_jacobian)) return false;
  const Mat34 M = ReadCamera(x);
  // Minus projects along: the scale of b, b eₖᵀ added to A, the scale of A.
  Eigen::Matrix<double, 12, 5> C;
  Mat34 d = Mat34::Zero();
  d.col(3) = M.col(3);
  C.col(0) = RowMajorVector(d);
  for (int k = 0; k < 3; ++k) {
    d.setZero();
    d.col(k) = M.col(3);
    C.col(1 + k) = RowMajorVector(d);
  }
  d.setZero();
  d.leftCols<3>() = M.leftCols<3>();
  C.col(4) = RowMajorVector(d);
  LeftInverseAlong<7>(ReadJacobian<7>(plus_jacobian), C, jacobian);
  return true;
}

// ---- further views ------------------------------------------------------------

bool OrthoViewManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  OrthoViewParameters p;
  if (!DecomposeOrthoView(ReadCamera(x), &p)) return false;
  const Mat3 U = p.U * ExpSO3(Vec3(delta[0], delta[1], delta[2]));
  const Mat3 V = p.V * ExpSO3(Vec3(0.0, delta[4], delta[5]));
  const double a = p.sigma1 + delta[6], b = delta[3], d = p.sigma2 + delta[7];
  Mat3 N = Mat3::Zero();
  N(0, 0) = 1.0;
  N(1, 1) = a;
  N(1, 2) = b;
  N(2, 2) = d;
  Mat34 M;
  M.leftCols<3>() = U * N * V.transpose();
  M.col(3) = p.s + Vec3(delta[8], delta[9], delta[10]);
  // The swap rule of further views: a camera is defined up to scale, so when
  // the (2,3) block outgrows 1 the whole camera is divided by σ_max(H).
  const double larger = LargestSingularValueUpperTriangular(a, b, d);
  if (larger > 1.0) M /= larger;
  if (!M.allFinite()) return false;
  WriteCamera(M, x_plus_delta);
  return true;
}

bool OrthoViewManifold::PlusJacobian(const double* x, double* jacobian) const {
  OrthoViewParameters p;
  if (!DecomposeOrthoView(ReadCamera(x), &p)) return false;
  const Mat3& U = p.U;
  const Mat3& V = p.V;
  const Mat3 S = Vec3(1.0, p.sigma1, p.sigma2).asDiagonal();
  const Mat3 I = Mat3::Identity();
  Mat34 dM = Mat34::Zero();
  for (int k = 0; k < 3; ++k) {
    dM.leftCols<3>() = U * Skew(I.col(k)) * S * V.transpose();
    WriteJacobianColumn(dM, k, 11, jacobian);
  }
  dM.leftCols<3>() = U.col(1) * V.col(2).transpose();
  WriteJacobianColumn(dM, 3, 11, jacobian);
  for (int k = 1; k < 3; ++k) {
    dM.leftCols<3>() = -U * S * Skew(I.col(k)) * V.transpose();
    WriteJacobianColumn(dM, 3 + k, 11, jacobian);
  }
  dM.leftCols<3>() = U.col(1) * V.col(1).transpose();
  WriteJacobianColumn(dM, 6, 11, jacobian);
  dM.leftCols<3>() = U.col(2) * V.col(2).transpose();
  WriteJacobianColumn(dM, 7, 11, jacobian);
  dM.leftCols<3>().setZero();
  for (int k = 0; k < 3; ++k) {
    dM.col(3) = I.col(k);
    WriteJacobianColumn(dM, 8 + k, 11, jacobian);
  }
  return true;
}

bool OrthoViewManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  OrthoViewParameters p;
  if (!DecomposeOrthoView(ReadCamera(x), &p)) return false;
  const Mat34 My = ReadCamera(y);
  if (!My.allFinite()) return false;
  // In the frame of x the chart is G = R(x) diag(1, T) R(y')ᵀ / c with T upper
  // triangular: the singular pair of G nearest (e1, e1) gives c and the first
  // columns of R(x) and R(y'); a Givens rotation about e1 makes the rest of
  // R(x)ᵀ c G R(y') upper triangular. Every y has this form, so Minus is exact
  // and depends on y only up to a positive scale.
  const Mat3 G = p.U.transpose() * My.leftCols<3>() * p.V;
  const Eigen::JacobiSVD<Mat3> svd(G, Eigen::ComputeFullU | Eigen::ComputeFullV);
  int k = 0;
  double best = -1.0;
  for (int i = 0; i < 3; ++i) {
    const double score = std::abs(svd.matrixU()(0, i)) + std::abs(svd.matrixV()(0, i));
    if (score > best) best = score, k = i;
  }
  Vec3 left = svd.matrixU().col(k), right = svd.matrixV().col(k);
  if (left(0) + right(0) < 0.0) {
    left = -left;
    right = -right;
  }
  const double value = svd.singularValues()(k);
  if (!(value > 0.0)) return false;
  const double c = 1.0 / value;
  const Mat3 R0 = ExpSO3(RotationVectorTakingE1To(left));
  const Vec3 yv = RotationVectorTakingE1To(right);
  const Mat3 Ry = ExpSO3(yv);
  const Eigen::Matrix2d B = (R0.transpose() * (c * G) * Ry).bottomRightCorner<2, 2>();
  // The branch of the Givens angle nearest 0, so that small steps give small x1.
  double theta = std::atan2(B(1, 0), B(0, 0));
  if (theta > 0.5 * kPi) theta -= kPi;
  if (theta <= -0.5 * kPi) theta += kPi;
  const Mat3 Rt = RotationAboutE1(theta);
  const Eigen::Matrix2d T = Rt.bottomRightCorner<2, 2>().transpose() * B;
  const Vec3 xv = LogSO3(R0 * Rt);
  const Vec3 ds = c * My.col(3) - p.s;
  const double out[11] = {xv(0), xv(1), xv(2), T(0, 1),          yv(1), yv(2),
                          T(0, 0) - p.sigma1, T(1, 1) - p.sigma2, ds(0), ds(1), ds(2)};
  for (int i = 0; i < 11; ++i) {
    if (!std::isfinite(out[i])) return false;
    y_minus_x[i] = out[i];
  }
  return true;
}

bool OrthoViewManifold::MinusJacobian(const double* x, double* jacobian) const {
  double plus_jacobian[12 * 11];
  if (!PlusJacobian(x, plus_jacobian)) return false;
  // Minus ignores the scale of y: it projects along x itself.
  Eigen::Matrix<double, 12, 1> C = Eigen::Map<const Vec12>(x);
  LeftInverseAlong<11>(ReadJacobian<11>(plus_jacobian), C, jacobian);
  return true;
}

// ---- the gauge ------------------------------------------------------------------

bool BringToOrthoGauge(int first, int second, Cameras* cameras, Points4* points,
                       std::string* why) {
  PSFM_CHECK(cameras != nullptr && points != nullptr);
  const int num_cameras = static_cast<int>(cameras->size());
  PSFM_CHECK_MSG(first >= 0 && first < num_cameras && second >= 0 && second < num_cameras,
                 "first = " << first << ", second = " << second << " with " << num_cameras
                            << " cameras");
  PSFM_CHECK_MSG(first != second, "first and second are both " << first);
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  auto camera = [](int i) { return "camera " + std::to_string(i); };
  for (int i = 0; i < num_cameras; ++i) {
    if (!(*cameras)[i].allFinite()) return fail(camera(i) + " is not finite");
  }
  std::vector<bool> is_point(points->cols(), true);
  for (Eigen::Index j = 0; j < points->cols(); ++j) {
    if (points->col(j).allFinite()) continue;
    if (!points->col(j).array().isNaN().all()) {
      return fail("point " + std::to_string(j) + " is not finite (and not an all-NaN column)");
    }
    is_point[j] = false;
  }

  // H1 = [M1⁺ | c1] takes camera first to [I | 0]; its inverse is [M1; c1ᵀ]
  // because c1 is orthogonal to the rows of M1.
  const Mat34& M1 = (*cameras)[first];
  const Svd svd1 = ComputeSvd(M1, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 s = svd1.singular_values;
  if (!(s(2) > 1e-12 * s(0))) return fail(camera(first) + " has rank < 3");
  const Vec4 c1 = svd1.V.col(3);
  Mat4 H1;
  H1.leftCols<3>() =
      svd1.V.leftCols<3>() * s.cwiseInverse().asDiagonal() * svd1.U.transpose();
  H1.col(3) = c1;
  Mat4 H1_inv;
  H1_inv.topRows<3>() = M1;
  H1_inv.row(3) = c1.transpose();

  // In that frame camera second is [B | e], e the epipole of c1. H2 = [I 0; vᵀ λ]
  // keeps [I | 0] and gives [B + e vᵀ | λ e]: v makes eᵀ(B + e vᵀ) = 0, λ
  // makes ‖λ e‖ = σ_max(B + e vᵀ), so that one positive scale finishes.
  const Mat34 M2 = (*cameras)[second] * H1;
  const Vec3 e = M2.col(3);
  const double ne = e.norm();
  if (!(ne > 1e-10 * (*cameras)[second].norm())) {
    return fail(camera(first) + " and " + camera(second) +
                " have the same centre (no baseline)");
  }
  const Vec3 e_unit = e / ne;
  const Vec3 v = -M2.leftCols<3>().transpose() * e_unit / ne;
  const Mat3 A = M2.leftCols<3>() + e * v.transpose();
  const Vec3 sa = A.jacobiSvd().singularValues();
  if (!(sa(1) > 1e-12 * sa(0))) {
    return fail("the fundamental matrix of cameras " + std::to_string(first) + " and " +
                std::to_string(second) + " has rank < 2");
  }
  const double lambda = sa(0) / ne;
  Mat4 H2 = Mat4::Identity();
  H2.block<1, 3>(3, 0) = v.transpose();
  H2(3, 3) = lambda;
  Mat4 H2_inv = Mat4::Identity();
  H2_inv.block<1, 3>(3, 0) = -v.transpose() / lambda;
  H2_inv(3, 3) = 1.0 / lambda;
  const Mat4 H = H1 * H2;
  const Mat4 H_inv = H2_inv * H1_inv;

  Cameras new_cameras(num_cameras);
  for (int i = 0; i < num_cameras; ++i) {
    if (i == first) {
      new_cameras[i].setZero();
      new_cameras[i].leftCols<3>().setIdentity();
    } else if (i == second) {
      new_cameras[i].leftCols<3>() = A / sa(0);
      new_cameras[i].col(3) = e_unit;
    } else {
      const Mat34 Mi = (*cameras)[i] * H;
      const double smax = Mi.leftCols<3>().jacobiSvd().singularValues()(0);
      if (!(smax > 0.0) || !std::isfinite(smax)) {
        return fail(camera(i) + " has a zero left 3x3 in the new frame");
      }
      new_cameras[i] = Mi / smax;
    }
  }
  Points4 new_points = *points;
  for (Eigen::Index j = 0; j < points->cols(); ++j) {
    if (!is_point[j]) continue;
    const Vec4 P = H_inv * points->col(j);
    const double n = P.norm();
    new_points.col(j) = n > 0.0 ? Vec4(P / n) : P;
  }
  *cameras = std::move(new_cameras);
  *points = std::move(new_points);
  return true;
}

}  // namespace psfm
