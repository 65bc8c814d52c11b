#include "psfm/geometry/fundamental.h"

#include <algorithm>
#include <cmath>

#include "psfm/geometry/camera.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

// The correspondences of frames 0 and 1 of a Bartoli scene (complete tracks).
void FirstTwoViews(const SyntheticScene& scene, std::vector<Vec2>* x1, std::vector<Vec2>* x2) {
  for (TrackIndex j = 0; j < scene.tracks.num_tracks(); ++j) {
    x1->push_back(Vec2(scene.tracks.Find(0, j)->x, scene.tracks.Find(0, j)->y));
    x2->push_back(Vec2(scene.tracks.Find(1, j)->x, scene.tracks.Find(1, j)->y));
  }
}

TEST(Fundamental, NoiseFreeTwoViewsSatisfyTheEpipolarConstraint) {
  BartoliSceneOptions options;
  options.noise_px = 0;
  const SyntheticScene scene = MakeBartoliScene(options, 3);
  std::vector<Vec2> x1, x2;
  FirstTwoViews(scene, &x1, &x2);
  Result<Mat3> F = EstimateFundamental8Point(x1, x2);
  ASSERT_TRUE(F.ok()) << F.status().ToString();
  EXPECT_NEAR(F->norm(), 1.0, 1e-12);
  EXPECT_LT(Eigen::JacobiSVD<Mat3>(*F).singularValues()(2), 1e-12);
  for (std::size_t k = 0; k < x1.size(); ++k) {
    // Algebraic residual relative to the scale of the points (~1000 px).
    EXPECT_LT(std::abs(x2[k].homogeneous().dot(*F * x1[k].homogeneous())), 1e-9 * 1e6);
  }
  // Epipoles are the images of the other camera's centre.
  const Vec3 e1 = scene.cameras[0] * CameraCenter(scene.cameras[1]);
  const Vec3 e2 = scene.cameras[1] * CameraCenter(scene.cameras[0]);
  EXPECT_LT(std::min((EpipoleInFirstView(*F) - e1.normalized()).norm(),
                     (EpipoleInFirstView(*F) + e1.normalized()).norm()), 1e-6);
  EXPECT_LT(std::min((EpipoleInSecondView(*F) - e2.normalized()).norm(),
                     (EpipoleInSecondView(*F) + e2.normalized()).norm()), 1e-6);
}

TEST(Fundamental, TooFewOrDegenerateCorrespondencesFail) {
  std::vector<Vec2> a(7, Vec2(1, 2)), b(7, Vec2(3, 4));
  EXPECT_FALSE(EstimateFundamental8Point(a, b).ok());
  std::vector<Vec2> c(10), d(10);
  for (int k = 0; k < 10; ++k) {
    c[k] = Vec2(k, 2 * k);  // all on one line in both views
    d[k] = Vec2(k + 1, 2 * k - 3);
  }
  EXPECT_FALSE(EstimateFundamental8Point(c, d).ok());
  EXPECT_THROW(EstimateFundamental8Point(c, a), UsageError);
}

double MedianSampson(const Mat3& F, const std::vector<Vec2>& x1, const std::vector<Vec2>& x2) {
  std::vector<double> d;
  for (std::size_t k = 0; k < x1.size(); ++k) d.push_back(std::sqrt(SampsonSquared(F, x1[k], x2[k])));
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

TEST(Fundamental, SampsonRefinementReachesTheNoiseFromAPerturbedStart) {
  BartoliSceneOptions options;
  options.noise_px = 0.5;
  const SyntheticScene scene = MakeBartoliScene(options, 3);
  std::vector<Vec2> x1, x2;
  FirstTwoViews(scene, &x1, &x2);
  const Mat3 truth = FundamentalFromCameras(scene.cameras[0], scene.cameras[1]);
  // A rank-3 start 1 % off in every entry: the result is rank 2, unit norm,
  // and fits as well as the true F (Sampson's median is 0.67 σ).
  Mat3 start = truth;
  for (int k = 0; k < 9; ++k) start(k) *= 1.0 + 0.01 * ((k % 3) - 1.0 + 0.3 * k);
  const Mat3 F = RefineFundamentalSampson(start, x1, x2);
  EXPECT_NEAR(F.norm(), 1.0, 1e-12);
  EXPECT_LT(Eigen::JacobiSVD<Mat3>(F).singularValues()(2), 1e-12);
  EXPECT_GT(MedianSampson(start, x1, x2), 1.0);
  EXPECT_LT(MedianSampson(F, x1, x2), 1.05 * MedianSampson(truth, x1, x2));
  const Result<Mat3> estimated = EstimateFundamentalSampson(x1, x2);
  ASSERT_TRUE(estimated.ok()) << estimated.status().ToString();
  EXPECT_LT(MedianSampson(*estimated, x1, x2), 1.05 * MedianSampson(truth, x1, x2));
  std::vector<Vec2> a(7, Vec2(1, 2)), b(7, Vec2(3, 4));
  EXPECT_FALSE(EstimateFundamentalSampson(a, b).ok());
}

TEST(Fundamental, CrossProductMatrix) {
  const Vec3 v(1, -2, 3), w(0.5, 4, -1);
  EXPECT_LT((CrossProductMatrix(v) * w - v.cross(w)).norm(), 1e-15);
}

}  // namespace
}  // namespace psfm
