// The per-point step of Mahamud et al.'s provably-convergent factorization
// (Table III, §3): with the rank-4 left factor U (3m × 4, orthonormal columns;
// U_i its 3 × 4 block of frame i) fixed, point j's depths z = (z_1j … z_mj)
// maximize the part of the scaled column d_j = (z_ij p_ij)_i that U spans,
//
//   max_z  zᵀ B_j z   subject to   zᵀ D_j z = 1,
//   B_j = diag(p_j)ᵀ U Uᵀ diag(p_j)   (B_ik = p_ijᵀ U_i U_kᵀ p_kj),
//   D_j = diag(|p_ij|²)               (the columns normalized once),
//
// the largest generalized eigenpair of (B_j, D_j). With w = D^{1/2} z it is the
// ordinary eigenproblem of Aᵀ A, A = [U_iᵀ p_ij / |p_ij|]_i (4 × m), whose top
// eigenvector is Aᵀ v / √λ for the top eigenpair (λ, v) of the 4 × 4 A Aᵀ: an
// m × m generalized eigenproblem solved as a 4 × 4 symmetric one, O(m) a point.
// Header only, templated on the scalar; tests/kernels check it against
// Eigen::GeneralizedSelfAdjointEigenSolver on (B_j, D_j).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace psfm {

template <typename Scalar>
struct ConvergentDepthStep {
  // z with zᵀ D z = 1 and Σ_i z_i |p_ij| ≥ 0 (depths positive in the main);
  // zero when λ = 0 (the point's column has no part in U's span).
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> depths;
  Scalar eigenvalue = 0;  // λ = max zᵀ B z, in [0, 1]
  // v, signed like z: A z̃ = √λ v for z̃ = D^{1/2} z, so that the point of the
  // rank-4 factorization is S^{-1/2} √λ v (Uᵀ d_j in U's coordinates).
  Eigen::Matrix<Scalar, 4, 1> direction = Eigen::Matrix<Scalar, 4, 1>::Zero();
};

// A: 4 × m, column i = U_iᵀ p_ij / |p_ij|; norms: |p_ij| (m, all > 0).
template <typename DerivedA, typename DerivedN>
ConvergentDepthStep<typename DerivedA::Scalar> SolveConvergentDepthStep(
    const Eigen::MatrixBase<DerivedA>& A, const Eigen::MatrixBase<DerivedN>& norms) {
  using Scalar = typename DerivedA::Scalar;
  using Vec4s = Eigen::Matrix<Scalar, 4, 1>;
  using Mat4s = Eigen::Matrix<Scalar, 4, 4>;
  static_assert(DerivedA::RowsAtCompileTime == 4 || DerivedA::RowsAtCompileTime == Eigen::Dynamic,
                "A has four rows");
  ConvergentDepthStep<Scalar> step;
  const Eigen::Index m = A.cols();
  step.depths.setZero(m);
  const Mat4s AAt = A * A.transpose();
  Eigen::SelfAdjointEigenSolver<Mat4s> eig(AAt);
  const Scalar lambda = eig.eigenvalues()(3) > Scalar(0) ? eig.eigenvalues()(3) : Scalar(0);
  step.eigenvalue = lambda;
  if (!(lambda > Scalar(0))) return step;
  const Vec4s v = eig.eigenvectors().col(3);
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> w = A.transpose() * v / std::sqrt(lambda);
  const Scalar sign = w.sum() < Scalar(0) ? Scalar(-1) : Scalar(1);
  w *= sign;
  step.depths = w.cwiseQuotient(norms.derived());
  step.direction = sign * v;
  return step;
}

// The library's own call (4 × m blocks and the norms as they are stored, in
// double) is compiled once, in src/kernels/convergent_depth_step.cc: the 4 × 4
// SelfAdjointEigenSolver inside costs GCC about 7 s a scalar type and file.
extern template ConvergentDepthStep<double> SolveConvergentDepthStep(
    const Eigen::MatrixBase<Eigen::Matrix<double, 4, Eigen::Dynamic>>&,
    const Eigen::MatrixBase<Eigen::Matrix<double, Eigen::Dynamic, 1>>&);

}  // namespace psfm
