#include "psfm/ba/smooth_two_view_manifold.h"

#include <cmath>

#include <Eigen/Dense>

#include "psfm/core/types.h"

namespace psfm {

namespace {

// Parameter blocks are row-major 3x4 cameras: entry (r, c) at 4 r + c.
using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
using Tangent = Eigen::Matrix<double, 12, 7>;

bool OnTheSet(const RowMajor34& M) {
  return M.allFinite() && M.col(3).squaredNorm() > 0.0 && M.leftCols<3>().squaredNorm() > 0.0;
}

// The gradients of ‖b‖², of the three entries of bᵀA and of ‖A‖², at a point
// of the set (there bᵀA = 0, so the last one needs no b part).
Eigen::Matrix<double, 12, 5> ConstraintGradients(const RowMajor34& M) {
  Eigen::Matrix<double, 12, 5> N = Eigen::Matrix<double, 12, 5>::Zero();
  for (int r = 0; r < 3; ++r) {
    N(4 * r + 3, 0) = M(r, 3);
    for (int k = 0; k < 3; ++k) {
      N(4 * r + k, 1 + k) = M(r, 3);
      N(4 * r + 3, 1 + k) = M(r, k);
      N(4 * r + k, 4) = M(r, k);
    }
  }
  return N;
}

// The last seven columns of the Householder Q of the gradients: an orthonormal
// basis of their complement that depends on x alone.
Tangent TangentBasis(const RowMajor34& M) {
  const Eigen::HouseholderQR<Eigen::Matrix<double, 12, 5>> qr(ConstraintGradients(M));
  const Mat12 Q = qr.householderQ();
  return Q.rightCols<7>();
}

// π(x + B δ) = y exactly when x + B δ = (s A_y + b_y cᵀ, t b_y) with s, t > 0
// (π drops the b_y cᵀ part and the positive scales): 12 linear equations
// `system` (δ, s, t, c) = −x in δ, s, t and c.
Mat12 InverseSystem(const Tangent& B, const RowMajor34& Y) {
  Mat12 system;
  system.leftCols<7>() = B;
  RowMajor34 column = RowMajor34::Zero();
  column.leftCols<3>() = -Y.leftCols<3>();
  system.col(7) = Eigen::Map<const Vec12>(column.data());
  column.setZero();
  column.col(3) = -Y.col(3);
  system.col(8) = Eigen::Map<const Vec12>(column.data());
  for (int k = 0; k < 3; ++k) {
    column.setZero();
    column.col(k) = -Y.col(3);
    system.col(9 + k) = Eigen::Map<const Vec12>(column.data());
  }
  return system;
}

}  // namespace

bool SmoothTwoViewManifold::Plus(const double* x, const double* delta,
                                 double* x_plus_delta) const {
  const Eigen::Map<const RowMajor34> X(x);
  if (!OnTheSet(X)) return false;
  const Eigen::Map<const Eigen::Matrix<double, 7, 1>> d(delta);
  Vec12 z = Eigen::Map<const Vec12>(x) + TangentBasis(X) * d;
  const Eigen::Map<const RowMajor34> Z(z.data());
  const double nb = Z.col(3).norm();
  if (!(nb > 0.0)) return false;
  const Vec3 b = Z.col(3) / nb;
  Mat3 A = Z.leftCols<3>();
  A -= b * (b.transpose() * A);
  const double nA = A.norm();
  if (!(nA > 0.0)) return false;
  A *= X.leftCols<3>().norm() / nA;
  Eigen::Map<RowMajor34> out(x_plus_delta);
  out.leftCols<3>() = A;
  out.col(3) = b;
  return out.allFinite();
}

bool SmoothTwoViewManifold::PlusJacobian(const double* x, double* jacobian) const {
  const Eigen::Map<const RowMajor34> X(x);
  if (!OnTheSet(X)) return false;
  Eigen::Map<Eigen::Matrix<double, 12, 7, Eigen::RowMajor>> J(jacobian);
  J = TangentBasis(X);
  return true;
}

bool SmoothTwoViewManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Eigen::Map<const RowMajor34> X(x), Y(y);
  if (!OnTheSet(X) || !OnTheSet(Y)) return false;
  const Mat12 system = InverseSystem(TangentBasis(X), Y);
  const Eigen::FullPivLU<Mat12> lu(system);
  if (!lu.isInvertible()) return false;
  const Vec12 solution = lu.solve(-Eigen::Map<const Vec12>(x));
  if (!(solution(7) > 0.0) || !(solution(8) > 0.0) || !solution.allFinite()) return false;
  Eigen::Map<Eigen::Matrix<double, 7, 1>> out(y_minus_x);
  out = solution.head<7>();
  return true;
}

bool SmoothTwoViewManifold::MinusJacobian(const double* x, double* jacobian) const {
  const Eigen::Map<const RowMajor34> X(x);
  if (!OnTheSet(X)) return false;
  // At y = x the solution of InverseSystem is (0, 1, 1, 0); moving y by dy
  // moves the right-hand side of `system` (d δ, ds, dt, dc) = dy, so Minus's
  // derivative is the first 7 rows of the system's inverse (and
  // MinusJacobian · PlusJacobian = I, the system's first 7 columns being B).
  const Eigen::FullPivLU<Mat12> lu(InverseSystem(TangentBasis(X), X));
  if (!lu.isInvertible()) return false;
  Eigen::Map<Eigen::Matrix<double, 7, 12, Eigen::RowMajor>> J(jacobian);
  J = lu.inverse().topRows<7>();
  return true;
}

}  // namespace psfm
