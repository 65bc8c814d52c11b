#include "psfm/geometry/triangulation.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Mat34 CameraAt(const Vec3& centre) {
  std::normal_distribution<double> g;
  const Vec3 z = -centre.normalized();
  const Vec3 x = z.cross(Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()))).normalized();
  Mat3 R;
  R << x.transpose(), z.cross(x).transpose(), z.transpose();
  Mat3 K;
  K << 700, 0, 512, 0, 700, 384, 0, 0, 1;
  Mat34 Rt;
  Rt << R, -R * centre;
  return K * Rt;
}

std::vector<Mat34> RandomCameras(int n) {
  std::normal_distribution<double> g;
  std::vector<Mat34> cameras;
  for (int i = 0; i < n; ++i)
    cameras.push_back(CameraAt(15.0 * Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng())).normalized()));
  return cameras;
}

std::vector<Vec2> ProjectAll(const std::vector<Mat34>& cameras, const Vec4& P) {
  std::vector<Vec2> out;
  for (const Mat34& M : cameras) out.push_back(Project(M, P));
  return out;
}

TEST(TriangulateLinear, RecoversANoiseFreePoint) {
  std::uniform_real_distribution<double> u(-2, 2);
  for (int views : {2, 3, 10}) {
    for (int trial = 0; trial < 10; ++trial) {
      const std::vector<Mat34> cameras = RandomCameras(views);
      const Vec3 X(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()));
      const std::vector<Vec2> pixels = ProjectAll(cameras, Homogeneous(X));
      const Result<Vec4> P = TriangulateLinear(cameras, pixels);
      ASSERT_TRUE(P.ok()) << P.status().ToString();
      EXPECT_NEAR(P->norm(), 1.0, 1e-14);
      EXPECT_LT((Dehomogenize(*P) - X).norm(), 1e-10);
      for (int i = 0; i < views; ++i) {
        EXPECT_LT((Project(cameras[i], *P) - pixels[i]).norm(), 1e-9);
        EXPECT_GT(ProjectiveDepth(cameras[i], *P), 0.0);
      }
    }
  }
}

TEST(TriangulateLinear, RecoversAPointAtInfinity) {
  const std::vector<Mat34> cameras = RandomCameras(3);
  const Vec4 direction = Vec4(0.3, -0.5, 0.8, 0.0).normalized();
  const Result<Vec4> P = TriangulateLinear(cameras, ProjectAll(cameras, direction));
  ASSERT_TRUE(P.ok()) << P.status().ToString();
  EXPECT_THAT(*P, testing::EqualsUpToScale(direction, 1e-10));
}

TEST(TriangulateLinear, IsIndifferentToTheScaleOfTheCameras) {
  std::vector<Mat34> cameras = RandomCameras(4);
  const Vec4 X(0.5, 1, -0.25, 1);
  const std::vector<Vec2> pixels = ProjectAll(cameras, X);
  cameras[0] *= 1e6;
  cameras[1] *= -1e-6;
  const Result<Vec4> P = TriangulateLinear(cameras, pixels);
  ASSERT_TRUE(P.ok());
  EXPECT_THAT(*P, testing::EqualsUpToScale(X, 1e-10));
}

TEST(TriangulateLinear, FailsWithOneView) {
  const std::vector<Mat34> cameras = RandomCameras(1);
  const Result<Vec4> P = TriangulateLinear(cameras, ProjectAll(cameras, Vec4(0, 0, 0, 1)));
  ASSERT_FALSE(P.ok());
  EXPECT_THAT(P.status().message(), ::testing::HasSubstr("at least 2"));
}

TEST(TriangulateLinear, FailsOnAPointOnTheBaseline) {
  // The point and both centres are collinear: the rays coincide.
  const Vec3 c1(10, 0, 3), c2(-10, 2, 1);
  const std::vector<Mat34> cameras = {CameraAt(c1), CameraAt(c2)};
  const Vec3 X = c1 + 0.3 * (c2 - c1);
  const Result<Vec4> P = TriangulateLinear(cameras, ProjectAll(cameras, Homogeneous(X)));
  ASSERT_FALSE(P.ok());
  EXPECT_EQ(P.status().code(), Status::Code::kFailed);
  EXPECT_THAT(P.status().message(), ::testing::HasSubstr("degenerate"));
}

TEST(TriangulateLinear, FailsOnCoincidentCentres) {
  const Vec3 c(3, 4, 12);
  const std::vector<Mat34> cameras = {CameraAt(c), CameraAt(c), CameraAt(c)};
  const Result<Vec4> P = TriangulateLinear(cameras, ProjectAll(cameras, Vec4(0.1, 0.2, 0.3, 1)));
  EXPECT_FALSE(P.ok());
}

TEST(TriangulateLinear, RefusesNonFiniteInputAndMismatchedSizes) {
  const std::vector<Mat34> cameras = RandomCameras(2);
  std::vector<Vec2> pixels = ProjectAll(cameras, Vec4(0, 0, 0, 1));
  pixels[1].y() = INFINITY;
  EXPECT_FALSE(TriangulateLinear(cameras, pixels).ok());
  pixels.pop_back();
  EXPECT_THROW(TriangulateLinear(cameras, pixels), UsageError);
}

TEST(TriangulateTracks, TriangulatesEveryTrackAndListsFailures) {
  const int F = 5, N = 40;
  const std::vector<Mat34> views = RandomCameras(F);
  const Cameras cameras(views.begin(), views.end());
  std::uniform_real_distribution<double> u(-2, 2);
  Points3 X(3, N);
  std::vector<Observation> obs;
  for (int j = 0; j < N; ++j) {
    X.col(j) = Vec3(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()));
    for (int f = 0; f < F; ++f) {
      if (j == 7 && f > 0) continue;             // track 7: one view only
      if (j % 2 == 1 && (f + j) % 3 == 0) continue;  // missing data elsewhere
      const Vec2 x = Project(cameras[f], Homogeneous(Vec3(X.col(j))));
      obs.push_back({x.x(), x.y(), f, j});
    }
  }
  const Tracks tracks(F, N, obs);
  std::vector<TrackIndex> failed = {99};
  const Points4 P = TriangulateTracks(tracks, cameras, &failed);
  ASSERT_EQ(P.cols(), N);
  EXPECT_EQ(failed, std::vector<TrackIndex>{7});
  EXPECT_TRUE(P.col(7).array().isNaN().all());
  for (int j = 0; j < N; ++j) {
    if (j == 7) continue;
    EXPECT_LT((Dehomogenize(P.col(j)) - X.col(j)).norm(), 1e-10) << "track " << j;
  }
  EXPECT_THROW(TriangulateTracks(tracks, Cameras(2)), UsageError);
}

}  // namespace
}  // namespace psfm
