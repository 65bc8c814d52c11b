#include "psfm/geometry/radial_distortion.h"

#include <cmath>

#include "support/test_support.h"

namespace psfm {
namespace {

RadialDistortion Lens(double k1, double k2) {
  RadialDistortion d;
  d.centre = Vec2(499.5, 374.5);
  d.unit = std::hypot(500.0, 375.0);  // the half-diagonal of a 1000 × 750 image
  d.k1 = k1;
  d.k2 = k2;
  return d;
}

TEST(RadialDistortion, JacobiansMatchCentralDifferences) {
  for (const auto& [k1, k2] : {std::pair{-0.3, 0.05}, std::pair{0.1, -0.02}, std::pair{0.0, 0.0}}) {
    const RadialDistortion d = Lens(k1, k2);
    const Vec2 x(812.25, 103.5);
    Eigen::Matrix2d d_point, d_k;
    DistortJacobians(d, x, &d_point, &d_k);
    const double h = 1e-4;
    for (int c = 0; c < 2; ++c) {
      Vec2 step = Vec2::Zero();
      step(c) = h;
      const Vec2 numeric = (Distort(d, x + step) - Distort(d, x - step)) / (2 * h);
      EXPECT_LT((numeric - d_point.col(c)).norm(), 1e-7) << "point " << c << ", k1 " << k1;
      RadialDistortion plus = d, minus = d;
      (c == 0 ? plus.k1 : plus.k2) += 1e-6;
      (c == 0 ? minus.k1 : minus.k2) -= 1e-6;
      const Vec2 numeric_k = (Distort(plus, x) - Distort(minus, x)) / 2e-6;
      EXPECT_LT((numeric_k - d_k.col(c)).norm(), 1e-5 * std::max(1.0, d_k.col(c).norm()))
          << "k" << c + 1;
    }
  }
}

TEST(RadialDistortion, UndistortInvertsDistortInsideTheFold) {
  const RadialDistortion d = Lens(-0.3, 0.05);
  for (const Vec2& x : {Vec2(499.5, 374.5), Vec2(0, 0), Vec2(999, 749), Vec2(700, 100)}) {
    Vec2 back;
    ASSERT_TRUE(Undistort(d, Distort(d, x), &back)) << x.transpose();
    EXPECT_LT((back - x).norm(), 1e-9) << x.transpose();
  }
  EXPECT_TRUE(Lens(0, 0).IsIdentity());
  EXPECT_EQ(Distort(Lens(0, 0), Vec2(3, 4)), Vec2(3, 4));
}

TEST(RadialDistortion, TheFoldIsWhereTheRadialMapStopsIncreasing) {
  // k2 = 0: 1 + 3 k1 ρ² = 0 at ρ = 1 / √(−3 k1).
  EXPECT_NEAR(MonotoneRadius(-0.3, 0.0), 1.0 / std::sqrt(0.9), 1e-15);
  EXPECT_TRUE(std::isinf(MonotoneRadius(0.1, 0.0)));
  EXPECT_TRUE(std::isinf(MonotoneRadius(0.0, 0.0)));
  // A positive k2 that outweighs k1: 9 k1² < 20 k2, no root.
  EXPECT_TRUE(std::isinf(MonotoneRadius(-0.3, 0.05)));
  // Negative k2: one positive root of 1 + 3 k1 s + 5 k2 s².
  const double r = MonotoneRadius(0.1, -0.02), s = r * r;
  EXPECT_NEAR(1 + 0.3 * s - 0.1 * s * s, 0.0, 1e-12);
  // Below it the map inverts; a distorted radius past the map's maximum does not.
  double radius = 0;
  EXPECT_TRUE(UndistortRadius(0.9 * r * (1 + 0.1 * s - 0.02 * s * s), 0.1, -0.02, &radius));
  EXPECT_FALSE(UndistortRadius(1.01 * r * (1 + 0.1 * s - 0.02 * s * s), 0.1, -0.02, &radius));
  EXPECT_FALSE(UndistortRadius(std::nan(""), 0.1, 0.0, &radius));
}

TEST(RadialDistortion, FocalNormalizedCoefficientsDescribeTheSameLens) {
  // BAL and COLMAP measure ρ in focal lengths; the same lens in half-diagonals.
  const double focal = 1200.0;
  const RadialDistortion d = FromFocalNormalized(-0.2, 0.03, focal, Vec2(499.5, 374.5), 625.0);
  double k1 = 0, k2 = 0;
  ToFocalNormalized(d, focal, &k1, &k2);
  EXPECT_NEAR(k1, -0.2, 1e-15);
  EXPECT_NEAR(k2, 0.03, 1e-15);
  RadialDistortion in_focals = d;
  in_focals.unit = focal;
  in_focals.k1 = -0.2;
  in_focals.k2 = 0.03;
  const Vec2 x(900, 80);
  EXPECT_LT((Distort(d, x) - Distort(in_focals, x)).norm(), 1e-9);
}

// One frame of a 1000 × 1000 image with the given observations.
Tracks OneFrame(const std::vector<Vec2>& points) {
  std::vector<Observation> obs;
  for (std::size_t j = 0; j < points.size(); ++j) {
    obs.push_back({points[j].x(), points[j].y(), 0, static_cast<TrackIndex>(j)});
  }
  Tracks tracks(1, static_cast<int>(points.size()), obs);
  std::vector<FrameInfo> infos(1);
  infos[0].width = infos[0].height = 1000;
  tracks.set_frame_infos(infos);
  return tracks;
}

TEST(RadialDistortion, ALensFoldsWhereItCannotReachAnObservation) {
  // k1 = −0.3 in half-diagonals reaches ρ 0.70 at most (ρ* = 1/√0.9, × 2/3).
  RadialDistortion lens;
  lens.centre = Vec2(499.5, 499.5);
  lens.unit = std::hypot(500.0, 500.0);
  lens.k1 = -0.3;
  const double highest = 2.0 / 3.0 / std::sqrt(0.9);
  const Tracks inside = OneFrame({lens.centre + Vec2(0.95 * highest * lens.unit, 0)});
  const Tracks beyond = OneFrame({lens.centre + Vec2(1.05 * highest * lens.unit, 0)});
  EXPECT_TRUE(FoldingLenses(inside, {lens}).empty());
  EXPECT_EQ(FoldingLenses(beyond, {lens}), std::vector<FrameIndex>{0});
  lens.k1 = 0.1;  // increasing everywhere
  EXPECT_TRUE(FoldingLenses(beyond, {lens}).empty());
  // A pipeline start beyond the fold is refused by name.
  lens.k1 = -0.3;
  Tracks with_lens = beyond;
  std::vector<FrameInfo> infos = with_lens.frame_infos();
  infos[0].label = 7;
  infos[0].lens = lens;
  with_lens.set_frame_infos(infos);
  const Result<Tracks> undistorted = UndistortByTheirLenses(with_lens);
  ASSERT_FALSE(undistorted.ok());
  EXPECT_THAT(undistorted.status().message(), ::testing::HasSubstr("in frame 7"));
  EXPECT_THAT(undistorted.status().message(), ::testing::HasSubstr("beyond the fold"));
}

TEST(RadialDistortion, ALensIsUndeterminedByFewOrCentralObservations) {
  const RadialDistortion lens = [] {
    RadialDistortion l;
    l.centre = Vec2(499.5, 499.5);
    l.unit = std::hypot(500.0, 500.0);
    return l;
  }();
  std::vector<Vec2> central, spread;
  for (int k = 0; k < 40; ++k) {
    const double a = 0.3 * k;
    central.push_back(lens.centre + 0.1 * lens.unit * Vec2(std::cos(a), std::sin(a)) * (k % 4 + 1) / 4.0);
    spread.push_back(lens.centre + 0.6 * lens.unit * Vec2(std::cos(a), std::sin(a)) * (k % 4 + 1) / 4.0);
  }
  EXPECT_TRUE(UndeterminedLenses(OneFrame(spread), {lens}).empty());
  const std::vector<UndeterminedLens> near = UndeterminedLenses(OneFrame(central), {lens});
  ASSERT_EQ(near.size(), 1u);
  EXPECT_THAT(near[0].why, ::testing::HasSubstr("within rho"));
  spread.resize(kMinLensObservations - 1);
  const std::vector<UndeterminedLens> few = UndeterminedLenses(OneFrame(spread), {lens});
  ASSERT_EQ(few.size(), 1u);
  EXPECT_EQ(few[0].why, "29 observations");
}

}  // namespace
}  // namespace psfm
