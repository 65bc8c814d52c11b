// The best rank-r approximation A ≈ U diag(s) Vᵀ (Eckart–Young), by a full SVD
// or by a warm-started subspace iteration that costs O(rows · cols · r) per
// call once warm. Both return the exact minimizer to the tolerance asked: the
// convergence proofs of the factorization methods need the true minimizer, not
// an approximation of it.
#pragma once

#include <cstdint>

#include "psfm/core/types.h"

namespace psfm {

struct TruncatedSvd {
  MatX U;                // rows x r, orthonormal columns
  VecX singular_values;  // r, descending
  MatX V;                // cols x r, orthonormal columns
  // Both factors carrying √s: L = U √s (rows x r), R = √s Vᵀ (r x cols).
  MatX Left() const;
  MatX Right() const;
};

// By a full (divide-and-conquer) SVD. `all_singular_values`, if given,
// receives every singular value (rank diagnostics).
TruncatedSvd BestRankApproximation(const MatX& A, int rank, VecX* all_singular_values = nullptr);

struct SubspaceIterationOptions {
  int oversampling = 4;  // extra basis vectors: convergence goes as (s_{r+k+1}/s_r)^2
  int max_sweeps = 100;  // then fall back to the full SVD
  // Converged when ||A v_i - s_i u_i|| <= tolerance * s_1 for the r leading pairs
  // (Aᵀ u_i = s_i v_i holds exactly by construction).
  double tolerance = 1e-13;
};

// Keeps the subspace of the previous call: in an iterative factorization the
// matrix changes little between iterations, and one or two sweeps suffice.
class SubspaceRankApproximation {
 public:
  explicit SubspaceRankApproximation(int rank, SubspaceIterationOptions options = {});

  const TruncatedSvd& Compute(const MatX& A);

  int last_sweeps() const { return last_sweeps_; }
  bool last_fell_back() const { return last_fell_back_; }
  std::int64_t total_fallbacks() const { return total_fallbacks_; }

 private:
  int rank_;
  SubspaceIterationOptions options_;
  MatX basis_;  // rows x (rank + oversampling), orthonormal
  TruncatedSvd result_;
  int last_sweeps_ = 0;
  bool last_fell_back_ = false;
  std::int64_t total_fallbacks_ = 0;
};

}  // namespace psfm
