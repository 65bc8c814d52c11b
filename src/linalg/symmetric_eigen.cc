// The explicit instantiations that symmetric_eigen.h declares extern.
#include "psfm/linalg/symmetric_eigen.h"

namespace psfm {

template SmallestEigenpair<4> ComputeSmallestEigenpair<4>(const Eigen::Matrix<double, 4, 4>&,
                                                          const Eigen::Matrix<double, 4, 1>*);
template SmallestEigenpair<12> ComputeSmallestEigenpair<12>(const Eigen::Matrix<double, 12, 12>&,
                                                            const Eigen::Matrix<double, 12, 1>*);

}  // namespace psfm
