#include "psfm/linalg/low_rank.h"

#include <Eigen/SVD>

#include "psfm/core/check.h"

namespace psfm {

LowRankFactors BestRankApproximation(const MatX& A, int rank) {
  PSFM_CHECK_MSG(rank >= 1 && rank <= std::min(A.rows(), A.cols()),
                 "rank " << rank << " for a " << A.rows() << " x " << A.cols() << " matrix");
  Eigen::BDCSVD<MatX> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VecX root = svd.singularValues().head(rank).cwiseSqrt();
  LowRankFactors out;
  out.left = svd.matrixU().leftCols(rank) * root.asDiagonal();
  out.right = root.asDiagonal() * svd.matrixV().leftCols(rank).transpose();
  out.singular_values = svd.singularValues();
  return out;
}

}  // namespace psfm
