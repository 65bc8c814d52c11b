#include "psfm/geometry/optimal_triangulation.h"

#include <cmath>

#include "psfm/geometry/fundamental.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

struct TwoViews {
  Mat34 P1, P2;
  Mat3 F;
};

// Two cameras looking at the origin from about 10 units, pixels of ~500.
TwoViews RandomTwoViews() {
  std::normal_distribution<double> g;
  TwoViews v;
  Mat3 K;
  K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  auto camera = [&](double angle) {
    const Mat3 R = Eigen::AngleAxisd(angle, Vec3(0.1 * g(testing::Rng()), 1, 0.1 * g(testing::Rng())).normalized())
                       .toRotationMatrix();
    Mat34 Rt;
    Rt << R, Vec3(0.2 * g(testing::Rng()), 0.2 * g(testing::Rng()), 10.0);
    return Mat34(K * Rt);
  };
  v.P1 = camera(0.0);
  v.P2 = camera(0.3);
  v.F = FundamentalFromCameras(v.P1, v.P2);
  return v;
}

Vec2 Project(const Mat34& P, const Vec4& X) { return (P * X).hnormalized(); }

// The squared distances to the nearest pair of corresponding epipolar lines,
// minimized over the pencil by dense sampling then golden-section refinement:
// a geometric oracle that shares nothing with the polynomial.
double BruteForceSquaredError(const Mat3& F, const Vec2& x1, const Vec2& x2) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullV);
  const Vec3 e1 = svd.matrixV().col(2);
  // With e1 finite (these cameras make sure of it), the lines through it by
  // angle, and for each the corresponding line F y of a point y on it.
  const Vec3 e = e1 / e1(2);
  auto cost = [&](double theta) {
    const Vec3 dir(std::cos(theta), std::sin(theta), 0.0);
    const Vec3 l1 = e.cross(dir);
    const Vec3 l2 = F * (e + dir);
    auto d2 = [](const Vec3& l, const Vec2& x) {
      const double r = l(0) * x(0) + l(1) * x(1) + l(2);
      return r * r / (l(0) * l(0) + l(1) * l(1));
    };
    return d2(l1, x1) + d2(l2, x2);
  };
  const int n = 200000;
  double best = 1e300, best_theta = 0;
  for (int k = 0; k < n; ++k) {
    const double theta = M_PI * k / n;
    const double c = cost(theta);
    if (c < best) {
      best = c;
      best_theta = theta;
    }
  }
  double lo = best_theta - M_PI / n, hi = best_theta + M_PI / n;
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int k = 0; k < 100; ++k) {
    const double a = hi - phi * (hi - lo), b = lo + phi * (hi - lo);
    if (cost(a) < cost(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return std::min(best, cost(0.5 * (lo + hi)));
}

TEST(OptimalTriangulation, NoiseFreeCorrespondencesAreLeftAlone) {
  for (int trial = 0; trial < 20; ++trial) {
    const TwoViews v = RandomTwoViews();
    std::normal_distribution<double> g;
    const Vec4 X(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()), 1.0);
    const Vec2 x1 = Project(v.P1, X), x2 = Project(v.P2, X);
    Result<CorrectedCorrespondence> c = CorrectCorrespondence(v.F, x1, x2);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_LT((c->x1 - x1).norm(), 1e-6);
    EXPECT_LT((c->x2 - x2).norm(), 1e-6);
    Result<Vec4> P = TriangulateOptimalTwoView(v.F, v.P1, v.P2, x1, x2);
    ASSERT_TRUE(P.ok());
    EXPECT_LT((P->hnormalized() - X.hnormalized()).norm(), 1e-6);
  }
}

TEST(OptimalTriangulation, NoisyCorrespondencesReachTheGeometricOptimum) {
  for (int trial = 0; trial < 30; ++trial) {
    const TwoViews v = RandomTwoViews();
    std::normal_distribution<double> g;
    const Vec4 X(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()), 1.0);
    const Vec2 t1 = Project(v.P1, X), t2 = Project(v.P2, X);
    const Vec2 x1 = t1 + 2.0 * Vec2(g(testing::Rng()), g(testing::Rng()));
    const Vec2 x2 = t2 + 2.0 * Vec2(g(testing::Rng()), g(testing::Rng()));
    Result<CorrectedCorrespondence> c = CorrectCorrespondence(v.F, x1, x2);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    // On corresponding epipolar lines...
    const Vec3 y1 = c->x1.homogeneous(), y2 = c->x2.homogeneous();
    EXPECT_LT(std::abs(y2.dot(v.F * y1)) / ((v.F * y1).head<2>().norm()), 1e-8);
    // ...no farther than the true images, which are on such lines too...
    EXPECT_LE(c->squared_error, (x1 - t1).squaredNorm() + (x2 - t2).squaredNorm() + 1e-9);
    // ...and at the minimum over the whole pencil.
    const double oracle = BruteForceSquaredError(v.F, x1, x2);
    EXPECT_NEAR(c->squared_error, oracle, 1e-6 * (1.0 + oracle));
    // The triangulated point reprojects exactly onto the corrected pair.
    Result<Vec4> P = TriangulateOptimalTwoView(v.F, v.P1, v.P2, x1, x2);
    ASSERT_TRUE(P.ok());
    EXPECT_LT((Project(v.P1, *P) - c->x1).norm(), 1e-6);
    EXPECT_LT((Project(v.P2, *P) - c->x2).norm(), 1e-6);
  }
}

TEST(OptimalTriangulation, WorksWithTheCanonicCamerasOfAnEstimatedF) {
  const TwoViews v = RandomTwoViews();
  Mat34 P1, P2;
  CanonicCameras(v.F, &P1, &P2);
  EXPECT_THAT(FundamentalFromCameras(P1, P2), testing::EqualsUpToScale(v.F, 1e-9));
  std::normal_distribution<double> g;
  const Vec4 X(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()), 1.0);
  const Vec2 x1 = Project(v.P1, X) + Vec2(0.5, -0.3), x2 = Project(v.P2, X) + Vec2(-0.2, 0.4);
  Result<Vec4> P = TriangulateOptimalTwoView(v.F, P1, P2, x1, x2);
  ASSERT_TRUE(P.ok());
  Result<CorrectedCorrespondence> c = CorrectCorrespondence(v.F, x1, x2);
  ASSERT_TRUE(c.ok());
  EXPECT_LT((Project(P1, *P) - c->x1).norm(), 1e-6);
  EXPECT_LT((Project(P2, *P) - c->x2).norm(), 1e-6);
}

TEST(OptimalTriangulation, RefusesNonFiniteInputAndRankDeficientF) {
  const TwoViews v = RandomTwoViews();
  Result<CorrectedCorrespondence> d = CorrectCorrespondence(v.F, Vec2(std::nan(""), 0), Vec2(1, 1));
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(d.status().message(), HasSubstr("non-finite"));
  Mat3 rank1 = Vec3(1, 2, 3) * Vec3(0.5, -1, 2).transpose();
  EXPECT_FALSE(CorrectCorrespondence(rank1, Vec2(1, 2), Vec2(3, 4)).ok());
}

}  // namespace
}  // namespace psfm
