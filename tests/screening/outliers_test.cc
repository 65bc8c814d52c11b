#include "psfm/screening/outliers.h"

#include <cmath>
#include <limits>

#include "psfm/eval/reprojection.h"
#include "support/test_support.h"

namespace psfm {
namespace {

// Two frames looking down z at points on a grid, observed exactly; then some
// observations moved by known amounts.
struct Fixture {
  Cameras cameras;
  Points4 points;
  std::vector<Observation> observations;
};

Fixture MakeFixture(int num_tracks) {
  Fixture f;
  for (int i = 0; i < 2; ++i) {
    Mat34 P = Mat34::Zero();
    P.leftCols<3>() = Mat3::Identity() * 100.0;
    P(2, 2) = 1.0;
    P(0, 3) = 10.0 * i;
    P(2, 3) = 5.0;
    f.cameras.push_back(P);
  }
  f.points.resize(4, num_tracks);
  for (int j = 0; j < num_tracks; ++j) {
    f.points.col(j) << 0.1 * (j % 10), 0.1 * (j / 10), 1.0, 1.0;
  }
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < num_tracks; ++j) {
      const Vec3 x = f.cameras[i] * f.points.col(j);
      f.observations.push_back({x(0) / x(2), x(1) / x(2), i, j});
    }
  }
  return f;
}

TEST(DetectOutliers, FixedThresholdFindsWhatIsFartherAndSkipsTracksWithoutPoint) {
  Fixture f = MakeFixture(20);
  f.observations[3].x += 5.0;    // frame 0, track 3: 5 px
  f.observations[25].y -= 2.5;   // frame 1, track 5: 2.5 px
  f.observations[27].x += 1.5;   // frame 1, track 7: below the threshold
  f.observations[30].x += 50.0;  // frame 1, track 10: no point, so not judged
  f.points.col(10).setConstant(std::numeric_limits<double>::quiet_NaN());
  const Tracks tracks(2, 20, f.observations);
  OutlierOptions options;
  options.threshold_px = 2.0;
  const OutlierDetection d = DetectOutliers(options, tracks, f.cameras, f.points);
  EXPECT_EQ(d.threshold_px, 2.0);
  EXPECT_EQ(d.observations, (std::vector<std::int64_t>{3, 25}));
  ASSERT_EQ(d.errors_px.size(), 2u);
  EXPECT_NEAR(d.errors_px[0], 5.0, 1e-9);
  EXPECT_NEAR(d.errors_px[1], 2.5, 1e-9);
  EXPECT_TRUE(d.frames_kept.empty());
}

// σ from the median error: errors of exactly 1 px everywhere give
// σ = 1 / sqrt(2 ln 2), so the threshold is 4 σ = 3.40 px.
TEST(DetectOutliers, AutomaticThresholdIsAMultipleOfTheRobustNoiseLevel) {
  Fixture f = MakeFixture(40);
  for (Observation& o : f.observations) o.x += 1.0;
  f.observations[5].x += 2.0;   // 3 px: kept
  f.observations[45].y += 3.0;  // sqrt(1 + 9) = 3.16 px: kept
  f.observations[50].x += 4.0;  // 5 px: out
  const Tracks tracks(2, 40, f.observations);
  const OutlierDetection d = DetectOutliers(OutlierOptions(), tracks, f.cameras, f.points);
  EXPECT_NEAR(d.sigma_px, 1.0 / std::sqrt(2.0 * std::log(2.0)), 1e-9);
  EXPECT_NEAR(d.threshold_px, 4.0 / std::sqrt(2.0 * std::log(2.0)), 1e-9);
  EXPECT_EQ(d.observations, (std::vector<std::int64_t>{50}));

  // Exact data: σ = 0, so the floor decides.
  const Fixture exact = MakeFixture(40);
  const OutlierDetection e =
      DetectOutliers(OutlierOptions(), Tracks(2, 40, exact.observations), exact.cameras, exact.points);
  EXPECT_EQ(e.threshold_px, OutlierOptions().min_threshold_px);
  EXPECT_TRUE(e.observations.empty());
}

TEST(DetectOutliers, AFrameKeepsItsOutliersRatherThanFallBelowTheMinimum) {
  Fixture f = MakeFixture(8);
  for (int j = 0; j < 3; ++j) f.observations[8 + j].x += 30.0;  // frame 1: 3 of 8 off
  f.observations[0].x += 30.0;                                   // frame 0: 1 of 8 off
  OutlierOptions options;
  options.threshold_px = 2.0;
  const OutlierDetection d = DetectOutliers(options, Tracks(2, 8, f.observations), f.cameras, f.points);
  EXPECT_EQ(d.observations, (std::vector<std::int64_t>{0}));
  EXPECT_EQ(d.frames_kept, (std::vector<FrameIndex>{1}));
}

TEST(RemoveObservations, TakesTheLastObservationOfATrackWithItAndKeepsTheNumbering) {
  // Three frames, three tracks; track 1 loses two of its three observations.
  std::vector<Observation> obs;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) obs.push_back({1.0 * i, 1.0 * j, i, j});
  }
  Tracks tracks(3, 3, obs);
  tracks.set_track_labels({70, 71, 72});
  std::vector<FrameInfo> infos(3);
  for (int i = 0; i < 3; ++i) infos[i].label = 10 + i;
  tracks.set_frame_infos(infos);
  std::vector<std::int64_t> removed = {4, 1, 8};  // (1,1), (0,1), (2,2)
  const Tracks kept = RemoveObservations(tracks, &removed);
  // (2,1) is the last of track 1, so it goes too.
  EXPECT_EQ(removed, (std::vector<std::int64_t>{1, 4, 7, 8}));
  EXPECT_EQ(kept.num_frames(), 3);
  EXPECT_EQ(kept.num_tracks(), 3);
  EXPECT_EQ(kept.num_observations(), 5);
  EXPECT_EQ(kept.track_length(1), 0);
  EXPECT_EQ(kept.track_length(2), 2);
  EXPECT_EQ(kept.track_label(2), 72);
  EXPECT_EQ(kept.frame_info(2).label, 12);
  // Removing the same set again changes nothing.
  std::vector<std::int64_t> again = removed;
  EXPECT_EQ(RemoveObservations(tracks, &again).num_observations(), 5);
  EXPECT_EQ(again, removed);
}

TEST(OutlierOptions, CheckNamesTheBadField) {
  OutlierOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  o.threshold_px = -1;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("threshold_px"));
  o = OutlierOptions();
  o.max_rounds = 0;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("max_rounds"));
}

}  // namespace
}  // namespace psfm
