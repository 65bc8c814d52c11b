// Eigen's dense decompositions as the references tests compare psfm's kernels
// with, compiled once here: a dynamic-size SelfAdjointEigenSolver or
// HouseholderQR costs 5–10 s of GCC's template instantiation in every test
// file that names one (docs/building.md), and tests need only their results.
#pragma once

#include "psfm/core/types.h"

namespace psfm::testing {

// The eigenvalues of a symmetric S in increasing order and their unit
// eigenvectors (columns), as Eigen::SelfAdjointEigenSolver gives them.
struct DenseEigen {
  VecX values;
  MatX vectors;
};
DenseEigen ReferenceSymmetricEigen(const MatX& S);
// B x = λ D x for symmetric B and positive definite D
// (Eigen::GeneralizedSelfAdjointEigenSolver); xᵀ D x = 1.
DenseEigen ReferenceGeneralizedEigen(const MatX& B, const MatX& D);

// The first A.cols() columns of the Q of A's Householder QR: an orthonormal
// basis of A's column space (A of full column rank).
MatX OrthonormalColumns(const MatX& A);

}  // namespace psfm::testing
