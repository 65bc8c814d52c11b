#include "psfm/core/tracks.h"

#include <cmath>

#include "psfm/core/check.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Tracks SmallTracks() {
  // 3 frames x 4 tracks, given out of order on purpose.
  std::vector<Observation> obs = {
      {1, 1, 2, 3}, {0, 0, 0, 0}, {2, 2, 1, 0}, {3, 3, 0, 2}, {4, 4, 1, 2},
      {5, 5, 2, 0}, {6, 6, 0, 1}, {7, 7, 2, 1},
  };
  return Tracks(3, 4, obs);
}

TEST(Tracks, SortsByFrameThenTrackAndIndexesBothWays) {
  const Tracks t = SmallTracks();
  ASSERT_EQ(t.num_frames(), 3);
  ASSERT_EQ(t.num_tracks(), 4);
  ASSERT_EQ(t.num_observations(), 8);
  for (std::int64_t k = 1; k < t.num_observations(); ++k) {
    const Observation &a = t.observation(k - 1), &b = t.observation(k);
    EXPECT_TRUE(a.frame < b.frame || (a.frame == b.frame && a.track < b.track));
  }
  EXPECT_EQ(t.frame_size(0), 3);
  EXPECT_EQ(t.frame_size(1), 2);
  EXPECT_EQ(t.frame_size(2), 3);
  EXPECT_EQ(t.track_length(0), 3);
  EXPECT_EQ(t.track_length(3), 1);
  for (TrackIndex j = 0; j < t.num_tracks(); ++j) {
    FrameIndex last = -1;
    for (std::int32_t k : t.track_observations(j)) {
      EXPECT_EQ(t.observation(k).track, j);
      EXPECT_GT(t.observation(k).frame, last);
      last = t.observation(k).frame;
    }
  }
  ASSERT_NE(t.Find(2, 3), nullptr);
  EXPECT_EQ(t.Find(2, 3)->x, 1);
  EXPECT_EQ(t.Find(1, 1), nullptr);
  EXPECT_NEAR(t.missing_fraction(), 1.0 - 8.0 / 12.0, 1e-15);
  EXPECT_EQ(t.CompleteTracks(), (std::vector<TrackIndex>{0}));
}

TEST(Tracks, MeasurementMatrixRoundTrip) {
  const Tracks t = SmallTracks();
  const MatX W = t.ToMeasurementMatrix();
  ASSERT_EQ(W.rows(), 6);
  ASSERT_EQ(W.cols(), 4);
  EXPECT_TRUE(std::isnan(W(2, 1)) && std::isnan(W(3, 1)));
  const Tracks back = Tracks::FromMeasurementMatrix(W);
  ASSERT_EQ(back.num_observations(), t.num_observations());
  for (std::int64_t k = 0; k < t.num_observations(); ++k) {
    EXPECT_EQ(back.observation(k).x, t.observation(k).x);
    EXPECT_EQ(back.observation(k).frame, t.observation(k).frame);
    EXPECT_EQ(back.observation(k).track, t.observation(k).track);
  }
}

TEST(Tracks, MisuseThrowsWithLocation) {
  EXPECT_THROW(Tracks(2, 2, {{0, 0, 2, 0}}), UsageError);
  EXPECT_THROW(Tracks(2, 2, {{0, 0, 0, 0}, {1, 1, 0, 0}}), UsageError);
  EXPECT_THROW(Tracks(2, 2, {{NAN, 0, 0, 0}}), UsageError);
  try {
    Tracks(1, 1, {{0, 0, 0, 5}});
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("tracks.cc:"));
  }
}

TEST(Tracks, SelectTracksRenumbersAndKeepsLabels) {
  Tracks t = SmallTracks();
  t.set_track_labels({10, 11, 12, 13});
  const Tracks s = t.SelectTracks({2, 0});
  ASSERT_EQ(s.num_tracks(), 2);
  EXPECT_EQ(s.track_label(0), 12);
  EXPECT_EQ(s.track_label(1), 10);
  EXPECT_EQ(s.track_length(0), 2);
  EXPECT_EQ(s.track_length(1), 3);
}

}  // namespace
}  // namespace psfm
