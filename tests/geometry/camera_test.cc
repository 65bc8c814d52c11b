#include "psfm/geometry/camera.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "support/test_support.h"

namespace psfm {
namespace {

Mat34 RandomCamera() {
  std::normal_distribution<double> g;
  Mat34 M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = g(testing::Rng());
  return M;
}

TEST(Project, DividesByTheThirdCoordinate) {
  Mat34 M;
  M << 100, 0, 50, 3,  //
      0, 200, 60, 4,   //
      0, 0, 1, 2;
  const Vec4 P(1, 2, 3, 1);
  const Vec3 x = M * P;
  const Vec2 p = Project(M, P);
  EXPECT_DOUBLE_EQ(p.x(), x(0) / x(2));
  EXPECT_DOUBLE_EQ(p.y(), x(1) / x(2));
  EXPECT_EQ(Project(M, Vec3(1, 2, 3)), p);
  // Homogeneous scale (even negative) does not matter.
  EXPECT_NEAR((Project(M, Vec4(-2.0 * P)) - p).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(ProjectiveDepth(M, P), 5.0);
}

TEST(Project, IsNaNOnThePrincipalPlane) {
  Mat34 M = Mat34::Zero();
  M.leftCols<3>() = Mat3::Identity();
  const Vec2 p = Project(M, Vec4(1, 2, 0, 1));
  EXPECT_TRUE(std::isnan(p.x()) && std::isnan(p.y()));
  EXPECT_EQ(ProjectiveDepth(M, Vec4(1, 2, 0, 1)), 0.0);
}

TEST(CameraCenter, IsTheUnitKernelWithNonNegativeW) {
  for (int trial = 0; trial < 20; ++trial) {
    const Mat34 M = RandomCamera();
    const Vec4 C = CameraCenter(M);
    EXPECT_NEAR(C.norm(), 1.0, 1e-14);
    EXPECT_GE(C(3), 0.0);
    EXPECT_LT((M * C).norm(), 1e-13 * M.norm());
  }
}

TEST(CameraCenter, OfAFiniteCameraIsItsOpticalCentre) {
  const Vec3 centre(3, -4, 12);
  Mat3 K;
  K << 800, 0, 320, 0, 800, 240, 0, 0, 1;
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  Mat34 Rt;
  Rt << R, -R * centre;
  const Mat34 M = K * Rt;
  EXPECT_LT((Dehomogenize(CameraCenter(M)) - centre).norm(), 1e-12);
  EXPECT_LT((Dehomogenize(CameraCenter(-1e-3 * M)) - centre).norm(), 1e-12);
}

TEST(CameraCenter, OfAnAffineCameraIsAtInfinity) {
  Mat34 M;
  M << 1, 0, 0, 5, 0, 1, 0, 7, 0, 0, 0, 1;
  const Vec4 C = CameraCenter(M);
  EXPECT_NEAR(std::abs(C(2)), 1.0, 1e-15);
  EXPECT_EQ(C(3), 0.0);
}

TEST(CameraCenter, OfARankDeficientMatrixIsStillInTheKernel) {
  Mat34 M = RandomCamera();
  M.row(2) = 2.0 * M.row(0) - M.row(1);  // rank 2: every 3x3 minor vanishes
  const Vec4 C = CameraCenter(M);
  EXPECT_NEAR(C.norm(), 1.0, 1e-12);
  EXPECT_LT((M * C).norm(), 1e-12 * M.norm());
}

TEST(NormalizedCamera, HasUnitFrobeniusNormAndTheSameDirection) {
  const Mat34 M = 37.0 * RandomCamera();
  const Mat34 N = NormalizedCamera(M);
  EXPECT_NEAR(N.norm(), 1.0, 1e-15);
  EXPECT_LT((N - M / M.norm()).norm(), 1e-15);
  EXPECT_EQ(NormalizedCamera(Mat34::Zero()), Mat34::Zero());
}

TEST(Homogeneous, RoundTripsAndIsNaNAtInfinity) {
  const Vec3 X(1.5, -2, 3);
  EXPECT_EQ(Dehomogenize(Homogeneous(X)), X);
  EXPECT_TRUE(Dehomogenize(Vec4(1, 2, 3, 0)).array().isNaN().all());
  Points3 Xs(3, 2);
  Xs << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(DehomogenizePoints(HomogeneousPoints(Xs)), Xs);
  EXPECT_EQ(HomogeneousPoints(Xs).row(3), Eigen::RowVector2d(1, 1));
  EXPECT_TRUE(AllFinite(Vec4(1, 2, 3, 4)));
  EXPECT_FALSE(AllFinite(Vec4(1, NAN, 3, 4)));
}

}  // namespace
}  // namespace psfm
