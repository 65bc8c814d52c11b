#include "psfm/geometry/resection.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "support/test_support.h"

namespace psfm {
namespace {

// A perspective camera 20 units from the origin looking at it, in pixels.
Mat34 RandomPixelCamera() {
  std::normal_distribution<double> g;
  const Vec3 centre = 20.0 * Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng())).normalized();
  const Vec3 z = -centre.normalized();
  const Vec3 x = z.cross(Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()))).normalized();
  Mat3 R;
  R << x.transpose(), z.cross(x).transpose(), z.transpose();
  Mat3 K;
  K << 900, 0.5, 640, 0, 880, 360, 0, 0, 1;
  Mat34 Rt;
  Rt << R, -R * centre;
  return K * Rt;
}

std::vector<Vec4> RandomPoints(int n) {
  std::uniform_real_distribution<double> u(-3, 3);
  std::vector<Vec4> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()), 1.0);
  return points;
}

std::vector<Vec2> ProjectAll(const Mat34& M, const std::vector<Vec4>& points) {
  std::vector<Vec2> out;
  for (const Vec4& P : points) out.push_back(Project(M, P));
  return out;
}

double MaxReprojectionError(const Mat34& M, const std::vector<Vec2>& x, const std::vector<Vec4>& P) {
  double worst = 0.0;
  for (std::size_t j = 0; j < P.size(); ++j) worst = std::max(worst, (Project(M, P[j]) - x[j]).norm());
  return worst;
}

TEST(ResectLinear, RecoversANoiseFreeCameraFromSixToManyPoints) {
  for (int n : {6, 7, 20, 500}) {
    const Mat34 M = RandomPixelCamera();
    const std::vector<Vec4> points = RandomPoints(n);
    const std::vector<Vec2> pixels = ProjectAll(M, points);
    const Result<Mat34> estimate = ResectLinear(pixels, points);
    ASSERT_TRUE(estimate.ok()) << estimate.status().ToString();
    EXPECT_NEAR(estimate->norm(), 1.0, 1e-14);
    EXPECT_THAT(*estimate, testing::EqualsUpToScale(M, 1e-10)) << "n = " << n;
    EXPECT_LT(MaxReprojectionError(*estimate, pixels, points), 1e-9) << "n = " << n;
    // Most points in front: positive depth.
    for (const Vec4& P : points) EXPECT_GT(ProjectiveDepth(*estimate, P), 0.0);
  }
}

TEST(ResectLinear, HandlesArbitraryHomogeneousScalesAndPointsAtInfinity) {
  const Mat34 M = RandomPixelCamera();
  const Vec3 axis = -Dehomogenize(CameraCenter(M)).normalized();
  std::vector<Vec4> points = RandomPoints(30);
  std::normal_distribution<double> g;
  for (std::size_t j = 0; j < points.size(); ++j) {
    if (j % 4 == 0) {
      // A direction the camera sees (near its axis), so that it projects into
      // the image: the test is about accuracy, not about huge pixel values.
      const Vec3 d = axis + 0.3 * Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()));
      points[j] = Vec4(d.x(), d.y(), d.z(), 0.0);
    }
    points[j] *= (j % 2 ? -1.0 : 1.0) * std::exp(3 * g(testing::Rng()));
  }
  const std::vector<Vec2> pixels = ProjectAll(M, points);
  const Result<Mat34> estimate = ResectLinear(pixels, points);
  ASSERT_TRUE(estimate.ok()) << estimate.status().ToString();
  EXPECT_THAT(*estimate, testing::EqualsUpToScale(M, 1e-10));
  EXPECT_LT(MaxReprojectionError(*estimate, pixels, points), 1e-9);
}

TEST(ResectLinear, WorksInAnyProjectiveFrame) {
  // Points H P and camera M H^{-1}: the same images. A random H can put points
  // near the plane at infinity, which the P^3 conditioning must survive.
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 10; ++trial) {
    // Condition number at most e^2: the test is about the frame, not about
    // the rounding an ill-conditioned H brings.
    Mat4 A;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) A(r, c) = g(testing::Rng());
    Eigen::JacobiSVD<Mat4> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vec4 s;
    for (int i = 0; i < 4; ++i) s(i) = std::exp(u(testing::Rng()));
    const Mat4 H = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
    const Mat34 M = RandomPixelCamera();
    const std::vector<Vec4> points = RandomPoints(40);
    const std::vector<Vec2> pixels = ProjectAll(M, points);
    std::vector<Vec4> moved;
    for (const Vec4& P : points) moved.push_back(H * P);
    const Result<Mat34> estimate = ResectLinear(pixels, moved);
    ASSERT_TRUE(estimate.ok()) << estimate.status().ToString();
    EXPECT_LT(MaxReprojectionError(*estimate, pixels, moved), 1e-9) << "trial " << trial;
  }
}

TEST(ResectLinear, IsAccurateUnderNoise) {
  const Mat34 M = RandomPixelCamera();
  const std::vector<Vec4> points = RandomPoints(200);
  std::vector<Vec2> pixels = ProjectAll(M, points);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (Vec2& x : pixels) x += Vec2(noise(testing::Rng()), noise(testing::Rng()));
  const Result<Mat34> estimate = ResectLinear(pixels, points);
  ASSERT_TRUE(estimate.ok());
  // Against the noise-free projections: well below the noise.
  double sum = 0.0;
  for (const Vec4& P : points) sum += (Project(*estimate, P) - Project(M, P)).norm();
  EXPECT_LT(sum / points.size(), 0.25);
}

TEST(ResectLinear, FailsOnTooFewPoints) {
  const Mat34 M = RandomPixelCamera();
  const std::vector<Vec4> points = RandomPoints(5);
  const Result<Mat34> estimate = ResectLinear(ProjectAll(M, points), points);
  ASSERT_FALSE(estimate.ok());
  EXPECT_EQ(estimate.status().code(), Status::Code::kFailed);
  EXPECT_THAT(estimate.status().message(), ::testing::HasSubstr("at least 6"));
}

TEST(ResectLinear, FailsOnCoplanarPoints) {
  const Mat34 M = RandomPixelCamera();
  std::vector<Vec4> points = RandomPoints(50);
  // Put them all on the plane x + 2y - z = 1 (noise in the images changes nothing).
  for (Vec4& P : points) P(2) = P(0) + 2 * P(1) - 1;
  std::vector<Vec2> pixels = ProjectAll(M, points);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (Vec2& x : pixels) x += Vec2(noise(testing::Rng()), noise(testing::Rng()));
  const Result<Mat34> estimate = ResectLinear(pixels, points);
  ASSERT_FALSE(estimate.ok());
  EXPECT_EQ(estimate.status().code(), Status::Code::kFailed);
  EXPECT_THAT(estimate.status().message(), ::testing::HasSubstr("coplanar"));
}

TEST(ResectLinear, FailsOnARankDeficientSystem) {
  // Points on a plane and a line through the camera centre are a critical
  // configuration (Hartley & Zisserman, 2nd ed., ch. 22): not coplanar, yet the camera
  // is not determined. Here: a line (in some plane) and a line through C.
  const Mat34 M = RandomPixelCamera();
  const Vec3 C = Dehomogenize(CameraCenter(M));
  std::vector<Vec4> points;
  for (int i = 0; i < 4; ++i) points.push_back(Homogeneous(Vec3(1, 0, 0) + i * Vec3(0.3, 0.5, 0.1)));
  for (int i = 1; i <= 4; ++i) points.push_back(Homogeneous(C + 0.1 * i * (Vec3(0, 1, 2) - C)));
  const Result<Mat34> estimate = ResectLinear(ProjectAll(M, points), points);
  ASSERT_FALSE(estimate.ok());
  EXPECT_EQ(estimate.status().code(), Status::Code::kFailed);
  EXPECT_THAT(estimate.status().message(), ::testing::HasSubstr("degenerate"));
}

TEST(ResectLinear, RefusesNonFiniteInputAndMismatchedSizes) {
  const Mat34 M = RandomPixelCamera();
  std::vector<Vec4> points = RandomPoints(10);
  std::vector<Vec2> pixels = ProjectAll(M, points);
  pixels[3].x() = NAN;
  EXPECT_FALSE(ResectLinear(pixels, points).ok());
  pixels.pop_back();
  EXPECT_THROW(ResectLinear(pixels, points), UsageError);
}

TEST(ResectFrames, ResectsEveryFrameAndSkipsNonFinitePoints) {
  const int F = 4, N = 30;
  Cameras truth;
  for (int f = 0; f < F; ++f) truth.push_back(RandomPixelCamera());
  const std::vector<Vec4> points = RandomPoints(N);
  Points4 P(4, N);
  for (int j = 0; j < N; ++j) P.col(j) = points[j];
  std::vector<Observation> obs;
  for (int f = 0; f < F; ++f)
    for (int j = 0; j < N; ++j) {
      if ((j + f) % 3 == 0) continue;  // missing data
      const Vec2 x = Project(truth[f], points[j]);
      obs.push_back({x.x(), x.y(), f, j});
    }
  const Tracks tracks(F, N, obs);
  P.col(4).setConstant(NAN);
  const Result<Cameras> cameras = ResectFrames(tracks, P);
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  ASSERT_EQ(cameras->size(), truth.size());
  for (int f = 0; f < F; ++f) EXPECT_THAT((*cameras)[f], testing::EqualsUpToScale(truth[f], 1e-10));
}

TEST(ResectFrames, NamesTheFrameThatFails) {
  const int N = 12;
  const Mat34 M = RandomPixelCamera();
  const std::vector<Vec4> points = RandomPoints(N);
  Points4 P(4, N);
  for (int j = 0; j < N; ++j) P.col(j) = points[j];
  std::vector<Observation> obs;
  for (int j = 0; j < N; ++j) {
    const Vec2 x = Project(M, points[j]);
    obs.push_back({x.x(), x.y(), 0, j});
    if (j < 5) obs.push_back({x.x(), x.y(), 1, j});  // frame 1 sees 5 points only
  }
  const Result<Cameras> cameras = ResectFrames(Tracks(2, N, obs), P);
  ASSERT_FALSE(cameras.ok());
  EXPECT_THAT(cameras.status().message(), ::testing::HasSubstr("frame 1"));
}

}  // namespace
}  // namespace psfm
