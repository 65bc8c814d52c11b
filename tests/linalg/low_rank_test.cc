#include "psfm/linalg/low_rank.h"

#include "psfm/core/check.h"

#include "support/dense_reference.h"
#include "support/test_support.h"

namespace psfm {
namespace {

MatX RandomMatrix(int rows, int cols) {
  std::normal_distribution<double> g;
  MatX A(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) A(r, c) = g(testing::Rng());
  return A;
}

// A matrix with the given singular values and random singular vectors.
MatX WithSpectrum(int rows, int cols, const VecX& s) {
  const MatX U = testing::OrthonormalColumns(RandomMatrix(rows, s.size()));
  const MatX V = testing::OrthonormalColumns(RandomMatrix(cols, s.size()));
  return U * s.asDiagonal() * V.transpose();
}

double ProjectionDistance(const MatX& U1, const MatX& U2) {
  return (U1 * U1.transpose() - U2 * U2.transpose()).norm();
}

TEST(LowRank, FullSvdIsTheEckartYoungMinimizer) {
  const MatX A = RandomMatrix(30, 50);
  VecX all;
  const TruncatedSvd svd = BestRankApproximation(A, 4, &all);
  EXPECT_EQ(all.size(), 30);
  const MatX approx = svd.Left() * svd.Right();
  EXPECT_NEAR((A - approx).squaredNorm(), all.tail(26).squaredNorm(), 1e-9);
  EXPECT_NEAR((svd.U.transpose() * svd.U - Mat4::Identity()).norm(), 0, 1e-12);
}

TEST(LowRank, SubspaceIterationMatchesFullSvdOnRandomMatrices) {
  for (int trial = 0; trial < 30; ++trial) {
    const int rows = 6 + trial, cols = 40 + 3 * trial;
    const MatX A = RandomMatrix(rows, cols);
    SubspaceRankApproximation subspace(4);
    const TruncatedSvd& a = subspace.Compute(A);
    const TruncatedSvd b = BestRankApproximation(A, 4);
    EXPECT_LT((a.singular_values - b.singular_values).norm(), 1e-10 * b.singular_values(0));
    EXPECT_LT(ProjectionDistance(a.U, b.U), 1e-8) << trial;
    EXPECT_NEAR((A - a.Left() * a.Right()).squaredNorm(), (A - b.Left() * b.Right()).squaredNorm(),
                1e-10 * A.squaredNorm());
  }
}

TEST(LowRank, WarmStartNeedsFewSweepsForASlightlyChangedMatrix) {
  VecX s(10);
  s << 10, 8, 6, 4, 1, 0.5, 0.25, 0.1, 0.05, 0.01;
  MatX A = WithSpectrum(60, 200, s);
  SubspaceRankApproximation subspace(4);
  subspace.Compute(A);
  const int cold = subspace.last_sweeps();
  A += 1e-6 * RandomMatrix(60, 200);
  const TruncatedSvd& warm = subspace.Compute(A);
  EXPECT_LE(subspace.last_sweeps(), cold);
  EXPECT_LE(subspace.last_sweeps(), 6);
  EXPECT_LT(ProjectionDistance(warm.U, BestRankApproximation(A, 4).U), 1e-8);
}

TEST(LowRank, RepeatedSingularValueAtTheRankBoundaryFallsBackToTheExactAnswer) {
  VecX s(6);
  s << 5, 4, 3, 2, 2, 2;  // s4 = s5 = s6: the rank-4 subspace is not unique
  const MatX A = WithSpectrum(20, 30, s);
  SubspaceIterationOptions options;
  options.oversampling = 0;
  options.max_sweeps = 20;
  SubspaceRankApproximation subspace(4, options);
  const TruncatedSvd& a = subspace.Compute(A);
  // Any rank-4 minimizer has the same residual.
  EXPECT_NEAR((A - a.Left() * a.Right()).squaredNorm(), 8.0, 1e-9);
  EXPECT_TRUE(subspace.last_fell_back() || subspace.last_sweeps() < 20);
}

TEST(LowRank, ExactlyLowRankAndZeroMatrices) {
  VecX s(3);
  s << 3, 2, 1;
  const MatX A = WithSpectrum(12, 15, s);  // rank 3 < 4
  SubspaceRankApproximation subspace(4);
  const TruncatedSvd& a = subspace.Compute(A);
  EXPECT_LT((A - a.Left() * a.Right()).norm(), 1e-12);
  const TruncatedSvd& z = subspace.Compute(MatX::Zero(12, 15));
  EXPECT_EQ(z.singular_values.norm(), 0.0);
  EXPECT_THROW(subspace.Compute(MatX::Zero(3, 3)), UsageError);
}

}  // namespace
}  // namespace psfm
