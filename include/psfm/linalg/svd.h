#pragma once
// Singular value decompositions of the shapes psfm solves, compiled once.
//
// Eigen::JacobiSVD of a matrix whose row count is dynamic instantiates its
// column-pivoting QR preconditioners for both tall and wide inputs: 10-30 s of
// compile time in every translation unit that uses one (docs/building.md), and
// psfm's library is compiled four times in CI. ComputeSvd is declared here and
// instantiated only in src/linalg/svd.cc, for the shapes below; a shape not
// listed there fails at link time (add it to the list). The result is Eigen's
// JacobiSVD with its default preconditioner, bit for bit.

#include <Eigen/Core>

namespace psfm {

struct Svd {
  Eigen::VectorXd singular_values;  // min(rows, cols), in decreasing order
  Eigen::MatrixXd U;                // empty unless asked for (Eigen's ComputeFullU/ThinU)
  Eigen::MatrixXd V;                // empty unless asked for (Eigen's ComputeFullV/ThinV)
};

// `options`: Eigen's decomposition options (Eigen::ComputeFullV, ...), 0 for the
// singular values alone. Instantiated for Rows × Cols in
// {Dynamic × Dynamic, Dynamic × 4, Dynamic × 9, Dynamic × 12, Dynamic × 16, 3 × 4, 4 × 3}.
template <int Rows, int Cols>
Svd ComputeSvd(const Eigen::Matrix<double, Rows, Cols>& A, unsigned options = 0);

}  // namespace psfm
