#include "psfm/io/blender_format.h"

#include <cstring>

#include "psfm/core/validation.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::SharedDataPath;
using ::psfm::testing::TempDir;

// The message of an input error starts with "source:line: " (line 0: "source: ").
::testing::AssertionResult FailsAt(const Result<RawTracks>& result, const std::string& source,
                                   long long line, const std::string& what) {
  if (result.ok()) return ::testing::AssertionFailure() << "parsed without error";
  const Status& s = result.status();
  const std::string prefix = LocatedMessage(source, line, "");
  if (s.code() != Status::Code::kInvalidInput || s.message().rfind(prefix, 0) != 0 ||
      s.message().find(what) == std::string::npos) {
    return ::testing::AssertionFailure() << "got '" << s.ToString() << "', expected '" << prefix
                                         << "...' mentioning '" << what << "'";
  }
  return ::testing::AssertionSuccess();
}

Tracks Validate(const RawTracks& raw, ValidationSummary* summary) {
  Result<Tracks> tracks = ValidateTracks(raw, ValidationOptions(), summary);
  EXPECT_TRUE(tracks.ok()) << tracks.status().ToString();
  return tracks.ok() ? *tracks : Tracks();
}

TEST(BlenderFormat, ReadsDesktop) {
  PSFM_REQUIRE_SHARED_DATA("blender_tracks/desktop_tracks.txt");
  Result<RawTracks> raw = ReadBlender(SharedDataPath("blender_tracks/desktop_tracks.txt"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "blender");
  EXPECT_EQ(raw->frames.size(), 250u);
  EXPECT_EQ(raw->observations.size(), 6085u);
  // The first pair of the file.
  EXPECT_EQ(raw->observations[0].x, 792.80);
  EXPECT_EQ(raw->observations[0].y, 84.80);
  EXPECT_EQ(raw->observations[0].line, 1);
  ValidationSummary summary;
  const Tracks tracks = Validate(*raw, &summary);
  // Measured: 26 tracks, all seen in 2 frames or more; the short row (239
  // frames) is padded; nothing dropped, no weak frame.
  EXPECT_EQ(tracks.num_frames(), 250);
  EXPECT_EQ(tracks.num_tracks(), 26);
  EXPECT_EQ(tracks.num_observations(), 6085);
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();
  EXPECT_TRUE(summary.weak_frames.empty()) << summary.BriefReport();
}

TEST(BlenderFormat, ReadsBackyard) {
  PSFM_REQUIRE_SHARED_DATA("blender_tracks/backyard_tracks.txt");
  Result<RawTracks> raw = ReadBlender(SharedDataPath("blender_tracks/backyard_tracks.txt"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->frames.size(), 100u);
  EXPECT_EQ(raw->observations.size(), 2399u);
  ValidationSummary summary;
  const Tracks tracks = Validate(*raw, &summary);
  // Measured: 63 tracks, none shorter than 2 frames: nothing dropped.
  EXPECT_EQ(tracks.num_frames(), 100);
  EXPECT_EQ(tracks.num_tracks(), 63);
  EXPECT_EQ(tracks.num_observations(), 2399);
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();
  // Measured: every frame sees at least 6 tracks.
  EXPECT_TRUE(summary.weak_frames.empty()) << summary.BriefReport();
}

TEST(BlenderFormat, RaggedRowsArePaddedAsMissing) {
  Result<RawTracks> raw = ParseBlender("1 2 -1 -1 5 6\n# a comment\n\n7 8\n-1 3 4 -1\n", "b.txt");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->frames.size(), 3u);
  EXPECT_EQ(raw->frames[2].label, 2);
  ASSERT_EQ(raw->observations.size(), 5u);
  EXPECT_EQ(raw->observations[1].frame, 2);
  EXPECT_EQ(raw->observations[2].track, 1);  // content lines count, comments do not
  EXPECT_EQ(raw->observations[2].line, 4);
  // Only the pair (-1, -1) is missing; a single -1 is a coordinate.
  EXPECT_EQ(raw->observations[3].x, -1);
  EXPECT_EQ(raw->observations[4].y, -1);
  EXPECT_EQ(raw->observations[4].track, 2);
}

TEST(BlenderFormat, RoundTripsBitForBit) {
  PSFM_REQUIRE_SHARED_DATA("blender_tracks/desktop_tracks.txt");
  Result<RawTracks> raw = ReadBlender(SharedDataPath("blender_tracks/desktop_tracks.txt"));
  ASSERT_TRUE(raw.ok());
  const Tracks tracks = Validate(*raw, nullptr);
  const std::string path = TempDir("blender") + "/desktop.txt";
  ASSERT_TRUE(WriteBlender(path, tracks).ok());
  Result<RawTracks> back_raw = ReadBlender(path);
  ASSERT_TRUE(back_raw.ok()) << back_raw.status().ToString();
  const Tracks back = Validate(*back_raw, nullptr);
  ASSERT_EQ(back.num_frames(), tracks.num_frames());
  ASSERT_EQ(back.num_observations(), tracks.num_observations());
  for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
    const Observation &a = tracks.observation(k), &b = back.observation(k);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.track, b.track);
    EXPECT_EQ(std::memcmp(&a.x, &b.x, sizeof a.x), 0);
    EXPECT_EQ(std::memcmp(&a.y, &b.y, sizeof a.y), 0);
  }
}

TEST(BlenderFormat, KeepsFramesNoTrackReaches) {
  // Frame 2 is empty: every row still writes it, so the count survives.
  const Tracks tracks(3, 2, {{1.25, 2, 0, 0}, {3, 4, 1, 0}, {5, 6, 0, 1}, {7, 8, 1, 1}});
  Result<std::string> text = FormatBlender(tracks);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(*text, "1.25 2 3 4 -1 -1\n5 6 7 8 -1 -1\n");
  Result<RawTracks> back = ParseBlender(*text, "b");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->frames.size(), 3u);
}

TEST(BlenderFormat, RefusesToWriteItsMissingMarker) {
  const Tracks tracks(2, 1, {{-1, -1, 0, 0}, {3, 4, 1, 0}});
  Result<std::string> text = FormatBlender(tracks);
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.status().code(), Status::Code::kUnsupported);
  const std::string path = TempDir("marker") + "/t.txt";
  const Status s = WriteBlender(path, tracks);
  EXPECT_EQ(s.code(), Status::Code::kUnsupported);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
}

TEST(BlenderFormat, MalformedFilesNameFileAndLine) {
  EXPECT_TRUE(FailsAt(ParseBlender("", "b"), "b", 0, "empty"));
  EXPECT_TRUE(FailsAt(ParseBlender("\n# nothing\n", "b"), "b", 2, "empty"));
  EXPECT_TRUE(FailsAt(ParseBlender("1 2 3 4\n1 2 3\n", "b"), "b", 2, "odd number of values (3)"));
  EXPECT_TRUE(FailsAt(ParseBlender("1 2 3 4\n1 2 x 4\n", "b"), "b", 2, "frame 1: not a number: 'x'"));
  EXPECT_TRUE(FailsAt(ParseBlender("1 2\n1e999 4\n", "b"), "b", 2, "'1e999'"));
  EXPECT_TRUE(FailsAt(ParseBlender(std::string("\x1f\x8b\x08\0\x12\x34 junk", 12), "b"), "b", 1,
                      "not a number"));
}

}  // namespace
}  // namespace psfm::io
