// Table III's per-point step against the m × m generalized eigenproblem it
// solves, (B_j, D_j), as Eigen's dense GeneralizedSelfAdjointEigenSolver
// solves it.
#include "psfm/kernels/convergent_depth_step.h"

#include <gtest/gtest.h>

#include "support/dense_reference.h"
#include "support/test_support.h"

namespace psfm {
namespace {

struct PointColumn {
  MatX U;      // 3m × 4, orthonormal columns
  MatX p;      // 3 × m, the point's image points (homogeneous)
  VecX norms;  // |p_i|
};

// A random orthonormal U and image points near (not on) its span, as in a
// factorization iterate: p_i = (U_i x) / z_i + noise.
PointColumn RandomColumn(int m, double noise) {
  std::normal_distribution<double> g;
  auto& rng = testing::Rng();
  MatX R(3 * m, 4);
  for (Eigen::Index k = 0; k < R.size(); ++k) R.data()[k] = g(rng);
  PointColumn c;
  c.U = testing::OrthonormalColumns(R);
  const Vec4 x(g(rng), g(rng), g(rng), 1.0);
  c.p.resize(3, m);
  c.norms.resize(m);
  for (int i = 0; i < m; ++i) {
    const double depth = 0.5 + std::abs(g(rng));
    c.p.col(i) = c.U.block(3 * i, 0, 3, 4) * x / depth + noise * Vec3(g(rng), g(rng), g(rng));
    c.norms(i) = c.p.col(i).norm();
  }
  return c;
}

TEST(ConvergentDepthStep, IsTheLargestGeneralizedEigenpairOfTheDepthProblem) {
  for (int m : {2, 3, 7, 36}) {
    for (double noise : {0.0, 0.05, 0.5}) {
      const PointColumn c = RandomColumn(m, noise);
      // B_ik = p_iᵀ U_i U_kᵀ p_k, D = diag(|p_i|²).
      MatX B(m, m);
      for (int i = 0; i < m; ++i) {
        for (int k = 0; k < m; ++k) {
          B(i, k) = c.p.col(i).dot(c.U.block(3 * i, 0, 3, 4) * c.U.block(3 * k, 0, 3, 4).transpose() *
                                   c.p.col(k));
        }
      }
      const MatX D = c.norms.cwiseAbs2().asDiagonal();
      const testing::DenseEigen reference = testing::ReferenceGeneralizedEigen(B, D);
      VecX z = reference.vectors.col(m - 1);
      z /= std::sqrt(z.dot(D * z));
      if (z.dot(c.norms) < 0) z = -z;

      Eigen::Matrix<double, 4, Eigen::Dynamic> A(4, m);
      for (int i = 0; i < m; ++i) A.col(i) = c.U.block(3 * i, 0, 3, 4).transpose() * c.p.col(i) / c.norms(i);
      const ConvergentDepthStep<double> step = SolveConvergentDepthStep(A, c.norms);

      EXPECT_NEAR(step.eigenvalue, reference.values(m - 1), 1e-12) << m << " " << noise;
      EXPECT_LE(step.eigenvalue, 1.0 + 1e-12);
      EXPECT_NEAR(step.depths.dot(D * step.depths), 1.0, 1e-12);
      EXPECT_LT((step.depths - z).norm(), 1e-9) << m << " " << noise;
      // The direction is Uᵀ d / √λ for d = the scaled column.
      VecX d(3 * m);
      for (int i = 0; i < m; ++i) d.segment<3>(3 * i) = step.depths(i) * c.p.col(i);
      EXPECT_LT((c.U.transpose() * d - std::sqrt(step.eigenvalue) * step.direction).norm(), 1e-12);
    }
  }
}

TEST(ConvergentDepthStep, WorksInSinglePrecision) {
  const PointColumn c = RandomColumn(9, 0.05);
  Eigen::Matrix<double, 4, Eigen::Dynamic> A(4, 9);
  for (int i = 0; i < 9; ++i) A.col(i) = c.U.block(3 * i, 0, 3, 4).transpose() * c.p.col(i) / c.norms(i);
  const ConvergentDepthStep<double> exact = SolveConvergentDepthStep(A, c.norms);
  const ConvergentDepthStep<float> single =
      SolveConvergentDepthStep(A.cast<float>().eval(), c.norms.cast<float>().eval());
  EXPECT_NEAR(single.eigenvalue, exact.eigenvalue, 1e-5);
  EXPECT_LT((single.depths.cast<double>() - exact.depths).norm(), 1e-4 * exact.depths.norm());
}

// A column orthogonal to U's span: λ = 0, no depths (the caller keeps its own).
TEST(ConvergentDepthStep, AColumnOutsideTheSpanHasNoDepths) {
  Eigen::Matrix<double, 4, Eigen::Dynamic> A = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, 3);
  const VecX norms = Vec3(1, 2, 3);
  const ConvergentDepthStep<double> step = SolveConvergentDepthStep(A, norms);
  EXPECT_EQ(step.eigenvalue, 0.0);
  EXPECT_EQ(step.depths, VecX::Zero(3));
}

}  // namespace
}  // namespace psfm
