// The best rank-r approximation A ≈ U V (Eckart–Young), split so that both
// factors carry the square roots of the singular values.
#pragma once

#include "psfm/core/types.h"

namespace psfm {

struct LowRankFactors {
  MatX left;        // rows(A) x r
  MatX right;       // r x cols(A)
  VecX singular_values;  // all of them, descending (for rank diagnostics)
};

// Exact minimizer of ||A - L R||_F over rank-r factors, by a full SVD. For the
// tall 3m x n data matrices of factorization this costs O(m n min(m, n)).
LowRankFactors BestRankApproximation(const MatX& A, int rank);

}  // namespace psfm
