#include "support/dense_reference.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "psfm/core/status.h"

namespace psfm::testing {

DenseEigen ReferenceSymmetricEigen(const MatX& S) {
  const Eigen::SelfAdjointEigenSolver<MatX> eig(S);
  PSFM_CHECK(eig.info() == Eigen::Success);
  return {eig.eigenvalues(), eig.eigenvectors()};
}

DenseEigen ReferenceGeneralizedEigen(const MatX& B, const MatX& D) {
  const Eigen::GeneralizedSelfAdjointEigenSolver<MatX> eig(B, D);
  PSFM_CHECK(eig.info() == Eigen::Success);
  return {eig.eigenvalues(), eig.eigenvectors()};
}

MatX OrthonormalColumns(const MatX& A) {
  return Eigen::HouseholderQR<MatX>(A).householderQ() * MatX::Identity(A.rows(), A.cols());
}

}  // namespace psfm::testing
