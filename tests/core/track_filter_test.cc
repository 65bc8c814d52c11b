#include "psfm/core/track_filter.h"

#include "psfm/core/check.h"

#include "support/test_support.h"

namespace psfm {
namespace {

TEST(TrackFilter, DropsTheLastObservationsAndThenShortTracks) {
  // Track 0 in frames 0..4, track 1 in frames 1..3, track 2 in frames 2..3.
  std::vector<Observation> obs;
  for (int f = 0; f < 5; ++f) obs.push_back({1.0 * f, 0, f, 0});
  for (int f = 1; f < 4; ++f) obs.push_back({1.0 * f, 1, f, 1});
  for (int f = 2; f < 4; ++f) obs.push_back({1.0 * f, 2, f, 2});
  Tracks tracks(5, 3, obs);
  tracks.set_track_labels({10, 11, 12});
  TrackFilterOptions options;
  options.drop_last_observations = 1;
  options.min_track_length = 2;
  TrackFilterSummary summary;
  const Tracks out = FilterTracks(tracks, options, &summary);
  ASSERT_EQ(out.num_tracks(), 2);
  EXPECT_EQ(out.track_label(0), 10);
  EXPECT_EQ(out.track_label(1), 11);
  EXPECT_EQ(out.track_length(0), 4);  // frames 0..3
  EXPECT_EQ(out.track_length(1), 2);  // frames 1..2
  EXPECT_EQ(out.observation(out.track_observations(0).back()).frame, 3);
  EXPECT_EQ(summary.dropped_tracks, 1);
  EXPECT_EQ(summary.dropped_observations, 1 + 1 + 2);
}

TEST(TrackFilter, DefaultsKeepEverything) {
  std::vector<Observation> obs = {{0, 0, 0, 0}, {1, 1, 1, 0}};
  const Tracks out = FilterTracks(Tracks(2, 1, obs), {});
  EXPECT_EQ(out.num_observations(), 2);
  TrackFilterOptions bad;
  bad.drop_last_observations = -1;
  EXPECT_THROW(FilterTracks(Tracks(2, 1, obs), bad), UsageError);
}

}  // namespace
}  // namespace psfm
