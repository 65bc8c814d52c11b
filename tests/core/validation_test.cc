#include "psfm/core/validation.h"

#include <cmath>

#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

RawTracks Raw(std::vector<RawObservation> obs, int frames = 3) {
  RawTracks raw;
  raw.source = "tracks.txt";
  raw.format = "test";
  for (int f = 0; f < frames; ++f) raw.frames.push_back({f, "", 0, 0, std::nullopt});
  raw.observations = std::move(obs);
  return raw;
}

// Track 7 in frames 0..2, track 3 in frames 0,1, track 5 only in frame 2.
std::vector<RawObservation> Basic() {
  return {{1, 1, 7, 0, 10}, {2, 2, 7, 1, 11}, {3, 3, 7, 2, 12}, {4, 4, 3, 0, 13},
          {5, 5, 3, 1, 14}, {6, 6, 5, 2, 15}};
}

TEST(ValidateTracks, DropsShortTracksAndCountsThem) {
  ValidationSummary s;
  ValidationOptions options;
  options.min_points_per_frame = 0;
  Result<Tracks> t = ValidateTracks(Raw(Basic()), options, &s);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->num_tracks(), 2);
  EXPECT_EQ(t->num_observations(), 5);
  EXPECT_EQ(t->track_label(0), 3);  // labels in ascending order
  EXPECT_EQ(t->track_label(1), 7);
  EXPECT_EQ(s.input_tracks, 3);
  EXPECT_EQ(s.input_observations, 6);
  EXPECT_EQ(s.dropped_tracks, 1);
  EXPECT_EQ(s.dropped_observations, 1);
  ASSERT_EQ(s.notes.size(), 1u);
  EXPECT_THAT(s.notes[0], HasSubstr("track 5"));
}

TEST(ValidateTracks, RejectsNonFiniteWithLocation) {
  std::vector<RawObservation> obs = Basic();
  obs[4].y = std::numeric_limits<double>::infinity();
  Result<Tracks> t = ValidateTracks(Raw(obs), {}, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.status().code(), Status::Code::kInvalidInput);
  EXPECT_THAT(t.status().message(), HasSubstr("tracks.txt:14:"));
  EXPECT_THAT(t.status().message(), HasSubstr("non-finite"));
}

TEST(ValidateTracks, DropsNonFiniteWhenAskedAndSaysSo) {
  std::vector<RawObservation> obs = Basic();
  obs[0].x = std::nan("");
  ValidationOptions options;
  options.nonfinite = ValidationOptions::Policy::kDrop;
  options.min_points_per_frame = 0;
  ValidationSummary s;
  Result<Tracks> t = ValidateTracks(Raw(obs), options, &s);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(s.nonfinite_observations, 1);
  EXPECT_EQ(t->num_observations(), 4);
  EXPECT_EQ(s.dropped_observations, 2);  // the NaN and the short track 5
  EXPECT_THAT(s.notes[0], HasSubstr("tracks.txt:10:"));
}

TEST(ValidateTracks, RejectsDuplicatesNamingBothLines) {
  std::vector<RawObservation> obs = Basic();
  obs.push_back({9, 9, 3, 1, 20});
  Result<Tracks> t = ValidateTracks(Raw(obs), {}, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(), HasSubstr("tracks.txt:20:"));
  EXPECT_THAT(t.status().message(), HasSubstr("line 14"));
  EXPECT_THAT(t.status().message(), HasSubstr("duplicate"));
}

TEST(ValidateTracks, DropsBothDuplicatesWhenAsked) {
  std::vector<RawObservation> obs = Basic();
  obs.push_back({9, 9, 7, 1, 20});
  ValidationOptions options;
  options.duplicates = ValidationOptions::Policy::kDrop;
  options.min_points_per_frame = 0;
  ValidationSummary s;
  Result<Tracks> t = ValidateTracks(Raw(obs), options, &s);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(s.duplicate_observations, 2);
  EXPECT_EQ(t->track_length(1), 2);  // track 7 keeps frames 0 and 2
}

TEST(ValidateTracks, FlagsWeakFramesAndDropsThemOnlyWhenAsked) {
  ValidationSummary s;
  Result<Tracks> t = ValidateTracks(Raw(Basic()), {}, &s);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(s.weak_frames.size(), 3u);  // every frame sees fewer than 6
  EXPECT_EQ(s.dropped_frames, 0);

  ValidationOptions options;
  options.min_points_per_frame = 2;
  options.drop_weak_frames = true;
  t = ValidateTracks(Raw(Basic()), options, &s);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  // Frame 2 sees tracks 7 and 5; 5 is dropped as short, so frame 2 sees only 7
  // and goes; then 7 still has frames 0, 1.
  EXPECT_EQ(t->num_frames(), 2);
  EXPECT_EQ(s.dropped_frames, 1);
  EXPECT_EQ(t->frame_info(1).label, 1);
  EXPECT_EQ(t->num_observations(), 4);
}

TEST(ValidateTracks, FrameOutOfRangeIsAnError) {
  std::vector<RawObservation> obs = Basic();
  obs[2].frame = 3;
  Result<Tracks> t = ValidateTracks(Raw(obs), {}, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(), HasSubstr("tracks.txt:12:"));
}

TEST(ValidateTracks, NothingLeftIsAnError) {
  Result<Tracks> t = ValidateTracks(Raw({{1, 1, 0, 0, 1}}), {}, nullptr);
  ASSERT_FALSE(t.ok());
  EXPECT_THAT(t.status().message(), HasSubstr("no usable observations"));
}

TEST(ValidateTracks, OptionsCheck) {
  ValidationOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.min_track_length = 0;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("min_track_length"));
  EXPECT_THROW(ValidateTracks(Raw(Basic()), options, nullptr), UsageError);
}

TEST(ValidateTracks, GroundTruthFollowsLabels) {
  RawTracks raw = Raw(Basic());
  raw.ground_truth.point_labels = {7, 3};
  raw.ground_truth.points = Points3(3, 2);
  raw.ground_truth.points << 1, 2, 3, 4, 5, 6;
  ValidationOptions options;
  options.min_points_per_frame = 0;
  Result<Tracks> t = ValidateTracks(raw, options, nullptr);
  ASSERT_TRUE(t.ok());
  const Points3 p = GroundTruthPointsFor(*t, raw.ground_truth);
  EXPECT_EQ(p.col(0), Vec3(2, 4, 6));  // track label 3
  EXPECT_EQ(p.col(1), Vec3(1, 3, 5));  // track label 7
}

}  // namespace
}  // namespace psfm
