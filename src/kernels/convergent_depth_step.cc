// The explicit instantiation that convergent_depth_step.h declares extern.
#include "psfm/kernels/convergent_depth_step.h"

namespace psfm {

template ConvergentDepthStep<double> SolveConvergentDepthStep(
    const Eigen::MatrixBase<Eigen::Matrix<double, 4, Eigen::Dynamic>>&,
    const Eigen::MatrixBase<Eigen::Matrix<double, Eigen::Dynamic, 1>>&);

}  // namespace psfm
