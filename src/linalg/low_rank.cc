#include "psfm/linalg/low_rank.h"

#include <algorithm>
#include <cmath>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "psfm/core/check.h"
#include "psfm/linalg/svd.h"

namespace psfm {

MatX TruncatedSvd::Left() const { return U * singular_values.cwiseSqrt().asDiagonal(); }
MatX TruncatedSvd::Right() const {
  return singular_values.cwiseSqrt().asDiagonal() * V.transpose();
}

TruncatedSvd BestRankApproximation(const MatX& A, int rank, VecX* all_singular_values) {
  PSFM_CHECK_MSG(rank >= 1 && rank <= std::min(A.rows(), A.cols()),
                 "rank " << rank << " for a " << A.rows() << " x " << A.cols() << " matrix");
  Eigen::BDCSVD<MatX> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  TruncatedSvd out;
  out.U = svd.matrixU().leftCols(rank);
  out.singular_values = svd.singularValues().head(rank);
  out.V = svd.matrixV().leftCols(rank);
  if (all_singular_values) *all_singular_values = svd.singularValues();
  return out;
}

SubspaceRankApproximation::SubspaceRankApproximation(int rank, SubspaceIterationOptions options)
    : rank_(rank), options_(options) {
  PSFM_CHECK(rank >= 1 && options.oversampling >= 0 && options.max_sweeps >= 1 &&
             options.tolerance > 0);
}

namespace {

// A deterministic, well-spread start (no global random state): entries from a
// fixed linear congruential sequence in [-1, 1].
MatX DeterministicStart(Eigen::Index rows, Eigen::Index cols) {
  MatX out(rows, cols);
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  for (Eigen::Index c = 0; c < cols; ++c) {
    for (Eigen::Index r = 0; r < rows; ++r) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      out(r, c) = static_cast<double>(state >> 11) * (2.0 / 9007199254740992.0) - 1.0;
    }
  }
  return out;
}

MatX Orthonormalize(const MatX& Y) {
  Eigen::HouseholderQR<MatX> qr(Y);
  return qr.householderQ() * MatX::Identity(Y.rows(), Y.cols());
}

}  // namespace

const TruncatedSvd& SubspaceRankApproximation::Compute(const MatX& A) {
  const Eigen::Index k = std::min<Eigen::Index>(rank_ + options_.oversampling,
                                                std::min(A.rows(), A.cols()));
  PSFM_CHECK_MSG(rank_ <= std::min(A.rows(), A.cols()),
                 "rank " << rank_ << " for a " << A.rows() << " x " << A.cols() << " matrix");
  last_fell_back_ = false;
  last_sweeps_ = 0;
  if (basis_.rows() != A.rows() || basis_.cols() != k) {
    basis_ = Orthonormalize(A * DeterministicStart(A.cols(), k));
  }
  for (int sweep = 1; sweep <= options_.max_sweeps; ++sweep) {
    last_sweeps_ = sweep;
    // Rayleigh–Ritz in span(basis): B = Qᵀ A = U_B S V_Bᵀ gives Aᵀ (Q U_B) = V_B S exactly.
    const MatX Bt = A.transpose() * basis_;  // cols x k
    const Svd small = ComputeSvd(Bt, Eigen::ComputeThinU | Eigen::ComputeThinV);
    result_.singular_values = small.singular_values.head(rank_);
    result_.V = small.U.leftCols(rank_);
    result_.U = basis_ * small.V.leftCols(rank_);
    // One product serves both the convergence test and the next sweep.
    const MatX AV = A * small.U;  // rows x k: A v_i, the power step
    const double scale = std::max(result_.singular_values(0), 1e-300);
    double worst = 0.0;
    for (int i = 0; i < rank_; ++i) {
      worst = std::max(worst, (AV.col(i) - result_.singular_values(i) * result_.U.col(i)).norm());
    }
    if (worst <= options_.tolerance * scale || result_.singular_values(0) == 0.0) return result_;
    basis_ = Orthonormalize(AV);
  }
  // Stalled (a near-repeated singular value at the rank boundary): the exact answer anyway.
  last_fell_back_ = true;
  ++total_fallbacks_;
  result_ = BestRankApproximation(A, rank_);
  basis_ = Orthonormalize(A * DeterministicStart(A.cols(), k));
  return result_;
}

}  // namespace psfm
