#include "psfm/eval/point_error.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Points3 RandomTruth(int n) {
  std::uniform_real_distribution<double> u(-100, 100);
  Points3 X(3, n);
  for (int j = 0; j < n; ++j) X.col(j) = Vec3(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()));
  return X;
}

TEST(PointErrorAfterProjectiveAlignment, IsZeroForAProjectivelyEquivalentReconstruction) {
  const Points3 truth = RandomTruth(30);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  const Points4 reconstructed = H0.inverse() * HomogeneousPoints(truth);
  const Result<PointErrorStats> s = PointErrorAfterProjectiveAlignment(reconstructed, truth);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->count, 30);
  EXPECT_EQ(s->missing, 0);
  EXPECT_LT(s->max, 1e-9 * 100);
  EXPECT_LE(s->mean, s->rms);
  EXPECT_LE(s->rms, s->max);
  EXPECT_THAT(s->alignment, testing::EqualsUpToScale(H0, 1e-9));
}

TEST(PointErrorAfterProjectiveAlignment, MeasuresInTheTruthsUnits) {
  // One point off by exactly 3 units among many exact ones: the least-squares
  // alignment (15 parameters) absorbs a little of it and spreads that over the
  // others, so the worst error is a bit under 3 and the mean a few times 3 / n.
  const int n = 200;
  const Points3 truth = RandomTruth(n);
  Points3 off = truth;
  off(0, 17) += 3.0;
  const Result<PointErrorStats> s = PointErrorAfterProjectiveAlignment(HomogeneousPoints(off), truth);
  ASSERT_TRUE(s.ok());
  EXPECT_GT(s->max, 2.5);
  EXPECT_LE(s->max, 3.0);
  EXPECT_GT(s->mean, 3.0 / n);
  EXPECT_LT(s->mean, 5 * 3.0 / n);
  // Scaled units scale the error.
  const Result<PointErrorStats> mm =
      PointErrorAfterProjectiveAlignment(HomogeneousPoints(1000.0 * off), 1000.0 * truth);
  ASSERT_TRUE(mm.ok());
  EXPECT_NEAR(mm->max, 1000.0 * s->max, 1e-6 * mm->max);
}

TEST(PointErrorAfterProjectiveAlignment, SkipsUnknownTruthAndCountsMissingPoints) {
  Points3 truth = RandomTruth(12);
  Points4 reconstructed = HomogeneousPoints(truth);
  truth.col(2).setConstant(NAN);
  reconstructed.col(5).setConstant(NAN);
  reconstructed.col(2).setConstant(NAN);  // unknown truth: neither measured nor missing
  const Result<PointErrorStats> s = PointErrorAfterProjectiveAlignment(reconstructed, truth);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->count, 10);
  EXPECT_EQ(s->missing, 1);
  EXPECT_LT(s->max, 1e-9);
}

TEST(PointErrorAfterProjectiveAlignment, FailsWhenTheAlignmentFails) {
  const Points3 truth = RandomTruth(4);
  const Result<PointErrorStats> s = PointErrorAfterProjectiveAlignment(HomogeneousPoints(truth), truth);
  EXPECT_FALSE(s.ok());
  EXPECT_THROW(PointErrorAfterProjectiveAlignment(Points4(4, 3), truth), UsageError);
}

}  // namespace
}  // namespace psfm
