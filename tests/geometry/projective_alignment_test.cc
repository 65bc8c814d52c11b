#include "psfm/geometry/projective_alignment.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Points3 RandomPoints(int n, double radius) {
  std::uniform_real_distribution<double> u(-radius, radius);
  Points3 X(3, n);
  for (int j = 0; j < n; ++j) X.col(j) = Vec3(u(testing::Rng()) + 3 * radius, u(testing::Rng()), u(testing::Rng()));
  return X;
}

// from_j = s_j H0^{-1} [X_j; 1] with random signs and scales s_j.
Points4 Unaligned(const Points3& X, const Mat4& H0) {
  std::normal_distribution<double> g;
  const Mat4 inverse = H0.inverse();
  Points4 from(4, X.cols());
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    from.col(j) = inverse * Homogeneous(Vec3(X.col(j))) * (j % 2 ? -1.0 : 1.0) * std::exp(g(testing::Rng()));
  }
  return from;
}

double MaxDistance(const Mat4& H, const Points4& from, const Points3& to) {
  double worst = 0.0;
  for (Eigen::Index j = 0; j < from.cols(); ++j) {
    if (!from.col(j).allFinite() || !to.col(j).allFinite()) continue;
    worst = std::max(worst, (Dehomogenize(H * from.col(j)) - to.col(j)).norm());
  }
  return worst;
}

TEST(AlignPointsProjective, RecoversRandomTransformsFromNoiseFreePoints) {
  for (int n : {5, 6, 50}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Points3 X = RandomPoints(n, 100.0);
      const Mat4 H0 = testing::RandomProjectiveTransform();
      const Points4 from = Unaligned(X, H0);
      const Result<Mat4> H = AlignPointsProjective(from, X);
      ASSERT_TRUE(H.ok()) << H.status().ToString();
      EXPECT_NEAR(H->norm(), 1.0, 1e-14);
      EXPECT_LT(MaxDistance(*H, from, X), 1e-9 * 100.0) << "n = " << n << ", trial " << trial;
      // H itself is less well determined than the points it maps when there
      // are few of them (5 random points can be nearly degenerate; up to 1e-6
      // over 200 seeds): compare it only with plenty of points.
      if (n >= 50) {
        EXPECT_THAT(*H, testing::EqualsUpToScale(H0, 1e-9));
      }
    }
  }
}

TEST(AlignPointsProjective, SkipsColumnsWithNaN) {
  const Points3 X = RandomPoints(20, 1.0);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Points4 from = Unaligned(X, H0);
  Points3 to = X;
  from.col(3).setConstant(NAN);
  to(1, 8) = NAN;
  to.col(9).setConstant(NAN);
  const Result<Mat4> H = AlignPointsProjective(from, to);
  ASSERT_TRUE(H.ok()) << H.status().ToString();
  EXPECT_LT(MaxDistance(*H, from, to), 1e-9);
}

TEST(AlignPointsProjective, RefinementLowersTheEuclideanErrorUnderNoise) {
  const Points3 X = RandomPoints(40, 10.0);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  const Points4 from = Unaligned(X, H0);
  Points3 noisy = X;
  std::normal_distribution<double> g(0.0, 0.2);
  for (Eigen::Index j = 0; j < noisy.cols(); ++j) noisy.col(j) += Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()));
  auto cost = [&](const Mat4& H) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < X.cols(); ++j) sum += (Dehomogenize(H * from.col(j)) - noisy.col(j)).squaredNorm();
    return sum;
  };
  PointAlignmentOptions linear_only;
  linear_only.max_refinement_iterations = 0;
  const Result<Mat4> linear = AlignPointsProjective(from, noisy, linear_only);
  const Result<Mat4> refined = AlignPointsProjective(from, noisy);
  ASSERT_TRUE(linear.ok() && refined.ok());
  EXPECT_LE(cost(*refined), cost(*linear));
  // 40 points, 15 parameters: the minimum is about σ² (3·40 - 15).
  EXPECT_LT(cost(*refined), 2.0 * 0.04 * (3 * 40 - 15));
  // And the fit is close to the truth, not only to the noise.
  EXPECT_LT(MaxDistance(*refined, from, X), 0.5);
}

TEST(AlignPointsProjective, FailsOnTooFewOrDegeneratePoints) {
  const Points3 X = RandomPoints(4, 1.0);
  const Result<Mat4> few = AlignPointsProjective(Unaligned(X, testing::RandomProjectiveTransform()), X);
  ASSERT_FALSE(few.ok());
  EXPECT_THAT(few.status().message(), ::testing::HasSubstr("at least 5"));

  Points3 planar = RandomPoints(30, 1.0);
  planar.row(2).setConstant(0.5);
  const Result<Mat4> flat = AlignPointsProjective(Unaligned(planar, testing::RandomProjectiveTransform()), planar);
  ASSERT_FALSE(flat.ok());
  EXPECT_EQ(flat.status().code(), Status::Code::kFailed);
  EXPECT_THAT(flat.status().message(), ::testing::HasSubstr("coplanar"));

  // Five points with four of them coplanar are no projective basis.
  Points3 four_coplanar = RandomPoints(5, 1.0);
  four_coplanar.block<1, 4>(2, 0).setConstant(0.25);
  const Result<Mat4> basis =
      AlignPointsProjective(Unaligned(four_coplanar, testing::RandomProjectiveTransform()), four_coplanar);
  ASSERT_FALSE(basis.ok());
  EXPECT_THAT(basis.status().message(), ::testing::HasSubstr("degenerate"));

  EXPECT_THROW(AlignPointsProjective(Points4(4, 3), Points3(3, 4)), UsageError);
}

TEST(AlignCamerasProjective, RecoversTheTransformBetweenCameraSets) {
  std::normal_distribution<double> g;
  for (int n : {2, 3, 10}) {
    const Mat4 H0 = testing::RandomProjectiveTransform();
    Cameras to, from;
    for (int i = 0; i < n; ++i) {
      Mat34 M;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) M(r, c) = g(testing::Rng());
      to.push_back(M);
      from.push_back(M * H0 * (i % 2 ? -2.0 : 0.5));  // from_i H0^{-1} ~ to_i
    }
    const Result<Mat4> H = AlignCamerasProjective(from, to);
    ASSERT_TRUE(H.ok()) << H.status().ToString();
    EXPECT_THAT(*H, testing::EqualsUpToScale(H0, 1e-9)) << "n = " << n;
    const Mat4 inverse = H->inverse();
    for (int i = 0; i < n; ++i) EXPECT_THAT(Mat34(from[i] * inverse), testing::EqualsUpToScale(to[i], 1e-9));
  }
}

TEST(AlignCamerasProjective, AgreesWithThePointAlignment) {
  // Cameras and points of one reconstruction moved by H0: both alignments find H0.
  std::normal_distribution<double> g;
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Cameras to, from;
  for (int i = 0; i < 3; ++i) {
    Mat34 M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = g(testing::Rng());
    to.push_back(M);
    from.push_back(M * H0);
  }
  const Points3 X = RandomPoints(10, 1.0);
  const Result<Mat4> by_cameras = AlignCamerasProjective(from, to);
  const Result<Mat4> by_points = AlignPointsProjective(Unaligned(X, H0), X);
  ASSERT_TRUE(by_cameras.ok() && by_points.ok());
  EXPECT_THAT(*by_cameras, testing::EqualsUpToScale(*by_points, 1e-8));
}

TEST(AlignCamerasProjective, FailsWithOneCamera) {
  const Cameras one = {Mat34::Identity()};
  EXPECT_FALSE(AlignCamerasProjective(one, one).ok());
  EXPECT_THROW(AlignCamerasProjective(one, Cameras(2, Mat34::Identity())), UsageError);
  const Cameras same = {Mat34::Identity(), Mat34::Identity()};
  EXPECT_FALSE(AlignCamerasProjective(same, same).ok());  // two identical cameras: degenerate
}

}  // namespace
}  // namespace psfm
