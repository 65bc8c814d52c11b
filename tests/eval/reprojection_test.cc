#include "psfm/eval/reprojection.h"

#include <cmath>
#include <iostream>
#include <limits>

#include "psfm/core/check.h"
#include "psfm/core/validation.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/matrix_format.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ComputeStats, MatchesAHandExample) {
  // Errors 3, 4, 0, 5 px: p = 4, Σ e² = 50.
  const ErrorStats s = ComputeStats({3.0, 4.0, 0.0, 5.0});
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(s.invalid, 0);
  EXPECT_DOUBLE_EQ(s.mean_px, 3.0);
  EXPECT_DOUBLE_EQ(s.max_px, 5.0);
  EXPECT_DOUBLE_EQ(s.sum_squared_px2, 50.0);
  EXPECT_DOUBLE_EQ(s.rms_px, std::sqrt(50.0 / 4.0));
  // Hong et al. 2016: sqrt(Σ ||r||² / (2 p)) = sqrt(50 / 8) = 2.5.
  EXPECT_DOUBLE_EQ(s.normalized_cost_px, 2.5);
  EXPECT_TRUE(s.valid());
}

TEST(ComputeStats, IsNaNWhenEmptyAndInfiniteWithInvalidErrors) {
  const ErrorStats empty = ComputeStats({});
  EXPECT_EQ(empty.count, 0);
  EXPECT_TRUE(std::isnan(empty.mean_px) && std::isnan(empty.normalized_cost_px));
  EXPECT_FALSE(empty.valid());
  const ErrorStats bad = ComputeStats({1.0, kInf, 2.0, std::nan("")});
  EXPECT_EQ(bad.count, 4);
  EXPECT_EQ(bad.invalid, 2);
  EXPECT_EQ(bad.mean_px, kInf);
  EXPECT_EQ(bad.max_px, kInf);
  EXPECT_EQ(bad.normalized_cost_px, kInf);
  EXPECT_FALSE(bad.valid());
}

// One camera [I | 0], one frame, three tracks.
struct Tiny {
  Tracks tracks{1, 3, {{0.0, 0.0, 0, 0}, {1.0, 1.0, 0, 1}, {2.0, 0.0, 0, 2}}};
  Cameras cameras{Mat34::Identity()};
  Points4 points = (Points4(4, 3) << 3, 2, 2,  //
                    4, 2, 0,                   //
                    1, 1, 1,                   //
                    1, 1, 1)
                       .finished();
};

TEST(ReprojectionErrors, AreEuclideanDistancesInObservationOrder) {
  const Tiny t;
  // Projections: (3, 4), (2, 2), (2, 0).
  const std::vector<double> e = ReprojectionErrors(t.tracks, t.cameras, t.points);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_DOUBLE_EQ(e[0], 5.0);
  EXPECT_DOUBLE_EQ(e[1], std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(e[2], 0.0);
  const Vec2 r = ReprojectionResidual(t.tracks.observation(0), t.cameras[0], t.points.col(0));
  EXPECT_EQ(r, Vec2(3, 4));
  const ErrorStats s = ReprojectionStats(t.tracks, t.cameras, t.points);
  EXPECT_DOUBLE_EQ(s.sum_squared_px2, 27.0);
  EXPECT_DOUBLE_EQ(s.normalized_cost_px, std::sqrt(27.0 / 6.0));
}

TEST(ReprojectionErrors, ReportsProjectionsThatAreNotFinite) {
  Tiny t;
  t.points(2, 1) = 0.0;  // track 1 on the principal plane of camera 0
  t.points(0, 2) = std::nan("");
  const std::vector<double> e = ReprojectionErrors(t.tracks, t.cameras, t.points);
  EXPECT_DOUBLE_EQ(e[0], 5.0);
  EXPECT_EQ(e[1], kInf);
  EXPECT_EQ(e[2], kInf);
  const ErrorStats s = ReprojectionStats(t.tracks, t.cameras, t.points);
  EXPECT_EQ(s.count, 3);
  EXPECT_EQ(s.invalid, 2);
  EXPECT_EQ(s.mean_px, kInf);
  EXPECT_EQ(s.normalized_cost_px, kInf);
  EXPECT_TRUE(ReprojectionResidual(t.tracks.observation(1), t.cameras[0], t.points.col(1)).array().isNaN().all());
  EXPECT_THROW(ReprojectionErrors(t.tracks, Cameras(2), t.points), UsageError);
  EXPECT_THROW(ReprojectionErrors(t.tracks, t.cameras, Points4(4, 2)), UsageError);
}

TEST(ResectedReprojectionStats, IsZeroOnNoiseFreeDataAndNearTheNoiseOtherwise) {
  MahamudSceneOptions options;
  options.noise_px = 0.0;
  const SyntheticScene clean = MakeMahamudScene(options, 7);
  const Result<ErrorStats> zero = ResectedReprojectionStats(clean.tracks, HomogeneousPoints(clean.points));
  ASSERT_TRUE(zero.ok()) << zero.status().ToString();
  EXPECT_EQ(zero->count, 300);
  EXPECT_LT(zero->max_px, 1e-9);

  options.noise_px = 1.0;
  const SyntheticScene noisy = MakeMahamudScene(options, 7);
  const Result<ErrorStats> s = ResectedReprojectionStats(noisy.tracks, HomogeneousPoints(noisy.points));
  ASSERT_TRUE(s.ok());
  // Residuals of a fit of 11 parameters to 60 values per frame: the normalized
  // cost is near σ sqrt(1 - 11/60) ≈ 0.9 σ, the mean near 1.25 σ times that.
  EXPECT_GT(s->normalized_cost_px, 0.7);
  EXPECT_LT(s->normalized_cost_px, 1.1);
  EXPECT_NEAR(s->mean_px, 1.25 * s->normalized_cost_px, 0.25);
}

TEST(ResectedReprojectionStats, CountsTracksWithoutAPointAsInvalid) {
  MahamudSceneOptions options;
  options.noise_px = 0.0;
  const SyntheticScene scene = MakeMahamudScene(options, 8);
  Points4 points = HomogeneousPoints(scene.points);
  points.col(3).setConstant(std::nan(""));
  const Result<ErrorStats> s = ResectedReprojectionStats(scene.tracks, points);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->invalid, options.num_views);  // track 3 in each frame
  EXPECT_EQ(s->mean_px, kInf);
}

TEST(TestViewStats, ResectsTheTestViewsFromThePoints) {
  MahamudSceneOptions options;
  options.noise_px = 0.0;
  const SyntheticScene clean = MakeMahamudScene(options, 9);
  const Result<ErrorStats> zero = TestViewStats(clean.test_tracks, HomogeneousPoints(clean.points));
  ASSERT_TRUE(zero.ok()) << zero.status().ToString();
  EXPECT_EQ(zero->count, 300);
  EXPECT_LT(zero->max_px, 1e-9);

  // Points off by 2 units (radius 100): the test views cannot fit them exactly.
  Points3 moved = clean.points;
  moved.row(0).array() += 2.0 * Eigen::RowVectorXd::LinSpaced(moved.cols(), -1, 1).array().square();
  const Result<ErrorStats> off = TestViewStats(clean.test_tracks, HomogeneousPoints(moved));
  ASSERT_TRUE(off.ok());
  EXPECT_GT(off->mean_px, 0.05);

  Tracks few(1, 30, {{1, 1, 0, 0}, {2, 2, 0, 1}});
  const Result<ErrorStats> fail = TestViewStats(few, HomogeneousPoints(clean.points));
  ASSERT_FALSE(fail.ok());
  EXPECT_THAT(fail.status().message(), ::testing::HasSubstr("frame 0"));
}

// The Oxford house: Oxford's own cameras, the points re-triangulated linearly
// from the measured tracks.
TEST(HouseReprojection, OxfordCamerasWithRetriangulatedPoints) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house_cameras.txt");
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  const Result<Cameras> cameras = io::ReadCameras(testing::SharedDataPath("oxford_house/house_cameras.txt"));
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  const Result<RawTracks> raw = io::ReadMatrix(testing::SharedDataPath("oxford_house/house.measurements.txt"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ValidationSummary summary;
  const Result<Tracks> tracks = ValidateTracks(*raw, ValidationOptions(), &summary);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  ASSERT_EQ(tracks->num_frames(), 10);
  ASSERT_EQ(cameras->size(), 10u);

  std::vector<TrackIndex> failed;
  const Points4 points = TriangulateTracks(*tracks, *cameras, &failed);
  EXPECT_TRUE(failed.empty());
  const ErrorStats s = ReprojectionStats(*tracks, *cameras, points);
  std::cout << "house, Oxford cameras + linear triangulation: " << s.count << " observations, mean "
            << s.mean_px << " px, rms " << s.rms_px << ", max " << s.max_px
            << ", normalized cost " << s.normalized_cost_px << "\n";
  // Measured (Release, Eigen 3.4): 2846 observations of 672 tracks; mean
  // 0.40511 px, rms 0.72731, max 16.230, normalized cost 0.51429. (Oxford's own
  // 3D points: 0.37 mean, 12.3 max, per ../shared/data/README.md; linear
  // triangulation minimizes an algebraic error, hence the larger worst case.)
  // The computation is deterministic: the bands only absorb rounding.
  EXPECT_EQ(s.count, 2846);
  EXPECT_EQ(s.invalid, 0);
  EXPECT_NEAR(s.mean_px, 0.40511, 0.001);
  EXPECT_NEAR(s.rms_px, 0.72731, 0.001);
  EXPECT_NEAR(s.max_px, 16.230, 0.01);
  EXPECT_NEAR(s.normalized_cost_px, 0.51429, 0.001);

  // Mahamud's protocol on the same points: cameras re-resected from them.
  // Measured: mean 0.41360 px, rms 0.73097, max 15.808.
  const Result<ErrorStats> resected = ResectedReprojectionStats(*tracks, points);
  ASSERT_TRUE(resected.ok()) << resected.status().ToString();
  EXPECT_NEAR(resected->mean_px, 0.41360, 0.001);
  EXPECT_NEAR(resected->rms_px, 0.73097, 0.001);
  EXPECT_NEAR(resected->max_px, 15.808, 0.01);
}

}  // namespace
}  // namespace psfm
