#include "psfm/factorization/affine_factorization.h"

#include "psfm/eval/reprojection.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

// Affine cameras (last row 0 0 0 1): unit projective depths are exact, so the
// rank-4 factorization must reproduce noise-free data to rounding.
Tracks AffineScene(int frames, int tracks, Cameras* cameras, Points4* points) {
  std::uniform_real_distribution<double> u(-1, 1);
  cameras->clear();
  for (int f = 0; f < frames; ++f) {
    Mat34 M;
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = 300 * u(testing::Rng());
    M.row(2) << 0, 0, 0, 1;
    cameras->push_back(M);
  }
  *points = Points4(4, tracks);
  std::vector<Observation> obs;
  for (int j = 0; j < tracks; ++j) {
    points->col(j) << u(testing::Rng()), u(testing::Rng()), u(testing::Rng()), 1;
    for (int f = 0; f < frames; ++f) {
      const Vec3 x = (*cameras)[f] * points->col(j);
      obs.push_back({x(0) / x(2), x(1) / x(2), f, j});
    }
  }
  return Tracks(frames, tracks, obs);
}

TEST(AffineFactorization, RecoversNoiseFreeAffineDataExactly) {
  Cameras truth;
  Points4 X;
  const Tracks tracks = AffineScene(6, 40, &truth, &X);
  Cameras cameras;
  Points4 points;
  const AffineFactorizationSummary s = RunAffineFactorization({}, tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.termination, Termination::kClosedForm);
  EXPECT_EQ(s.complete_tracks, 40);
  ASSERT_EQ(s.history.size(), 1u);
  const ErrorStats stats = ReprojectionStats(tracks, cameras, points);
  EXPECT_LT(stats.max_px, 1e-8);
  EXPECT_NEAR(s.history[0].max_error_px, stats.max_px, 1e-12);
  // Rank 4 exactly: the fifth singular value vanishes.
  EXPECT_LT(s.singular_values(4), 1e-10 * s.singular_values(0));
}

TEST(AffineFactorization, PerspectiveSceneGivesAFiniteStart) {
  MahamudSceneOptions options;
  const SyntheticScene scene = MakeMahamudScene(options, 7);
  Cameras cameras;
  Points4 points;
  const AffineFactorizationSummary s = RunAffineFactorization({}, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
  EXPECT_EQ(stats.invalid, 0);
  EXPECT_TRUE(std::isfinite(stats.mean_px));
  EXPECT_GT(stats.mean_px, options.noise_px * 0.5);  // unit depths are only an approximation
}

TEST(AffineFactorization, MissingDataUsesCompleteTracksAndWarns) {
  Cameras truth;
  Points4 X;
  const Tracks full = AffineScene(5, 30, &truth, &X);
  std::vector<Observation> obs;
  for (const Observation& o : full.observations()) {
    if (o.track >= 20 && o.frame == o.track % 5) continue;  // tracks 20.. miss one frame
    obs.push_back(o);
  }
  const Tracks tracks(5, 30, obs);
  Cameras cameras;
  Points4 points;
  const AffineFactorizationSummary s = RunAffineFactorization({}, tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.complete_tracks, 20);
  EXPECT_EQ(s.triangulated_tracks, 10);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_EQ(s.warnings[0].code, "missing_data");
  EXPECT_THAT(s.warnings[0].message, HasSubstr("bilinear"));
  EXPECT_LT(ReprojectionStats(tracks, cameras, points).max_px, 1e-6);
}

TEST(AffineFactorization, TooFewCompleteTracksFailsAndPointsToBilinear) {
  Cameras truth;
  Points4 X;
  const Tracks full = AffineScene(4, 20, &truth, &X);
  std::vector<Observation> obs;
  for (const Observation& o : full.observations()) {
    if (o.track >= 5 && o.frame == o.track % 4) continue;
    obs.push_back(o);
  }
  Cameras cameras;
  Points4 points;
  const AffineFactorizationSummary s =
      RunAffineFactorization({}, Tracks(4, 20, obs), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.termination, Termination::kFailed);
  EXPECT_THAT(s.message, HasSubstr("5 of 20 tracks are complete"));
  EXPECT_THAT(s.message, HasSubstr("--method auto or bilinear"));
}

TEST(AffineFactorization, OptionsCheck) {
  AffineFactorizationOptions options;
  options.min_complete_tracks = 3;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  Cameras c;
  Points4 p;
  EXPECT_THROW(RunAffineFactorization(options, Tracks(), &c, &p), UsageError);
}

}  // namespace
}  // namespace psfm
