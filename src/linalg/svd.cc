#include "psfm/linalg/svd.h"

#include <Eigen/SVD>

namespace psfm {

template <int Rows, int Cols>
Svd ComputeSvd(const Eigen::Matrix<double, Rows, Cols>& A, unsigned options) {
  const Eigen::JacobiSVD<Eigen::Matrix<double, Rows, Cols>> svd(A, options);
  Svd out;
  out.singular_values = svd.singularValues();
  if (svd.computeU()) out.U = svd.matrixU();
  if (svd.computeV()) out.V = svd.matrixV();
  return out;
}

#define PSFM_INSTANTIATE_SVD(ROWS, COLS) \
  template Svd ComputeSvd<ROWS, COLS>(const Eigen::Matrix<double, ROWS, COLS>&, unsigned);
PSFM_INSTANTIATE_SVD(Eigen::Dynamic, Eigen::Dynamic)
PSFM_INSTANTIATE_SVD(Eigen::Dynamic, 4)
PSFM_INSTANTIATE_SVD(Eigen::Dynamic, 9)
PSFM_INSTANTIATE_SVD(Eigen::Dynamic, 12)
PSFM_INSTANTIATE_SVD(Eigen::Dynamic, 16)
PSFM_INSTANTIATE_SVD(3, 4)
PSFM_INSTANTIATE_SVD(4, 3)
#undef PSFM_INSTANTIATE_SVD

}  // namespace psfm
