#include "psfm/io/matrix_format.h"

#include <cmath>
#include <cstring>

#include "psfm/core/validation.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::SharedDataPath;

// The message of an input error starts with "source:line: " (line 0: "source: ").
::testing::AssertionResult FailsAt(const Result<RawTracks>& result, const std::string& source,
                                   long long line, const std::string& what) {
  if (result.ok()) return ::testing::AssertionFailure() << "parsed without error";
  const Status& s = result.status();
  const std::string prefix = LocatedMessage(source, line, "");
  if (s.code() != Status::Code::kInvalidInput || s.message().rfind(prefix, 0) != 0 ||
      s.message().find(what) == std::string::npos) {
    return ::testing::AssertionFailure()
           << "got '" << s.ToString() << "', expected invalid input '" << prefix << "...'"
           << " mentioning '" << what << "'";
  }
  return ::testing::AssertionSuccess();
}

struct Counts {
  int frames, tracks;
  std::int64_t observations;
};

Tracks ReadAndValidate(const std::string& path, ValidationSummary* summary) {
  Result<RawTracks> raw = ReadMatrix(path);
  EXPECT_TRUE(raw.ok()) << raw.status().ToString();
  if (!raw.ok()) return Tracks();
  EXPECT_EQ(raw->format, "matrix");
  Result<Tracks> tracks = ValidateTracks(*raw, ValidationOptions(), summary);
  EXPECT_TRUE(tracks.ok()) << tracks.status().ToString();
  return tracks.ok() ? *tracks : Tracks();
}

void ExpectCounts(const std::string& relative, Counts expected) {
  ValidationSummary summary;
  const Tracks tracks = ReadAndValidate(SharedDataPath(relative), &summary);
  EXPECT_EQ(tracks.num_frames(), expected.frames) << relative;
  EXPECT_EQ(tracks.num_tracks(), expected.tracks) << relative;
  EXPECT_EQ(tracks.num_observations(), expected.observations) << relative;
  // Measured: none of the three published matrices has a track seen in fewer
  // than two frames, a duplicate or a non-finite value: nothing is dropped.
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();
  EXPECT_EQ(summary.dropped_tracks, 0) << summary.BriefReport();
}

TEST(MatrixFormat, ReadsOxfordHouse) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  ExpectCounts("oxford_house/house.measurements.txt", {10, 672, 2846});
}

TEST(MatrixFormat, ReadsOxfordCorridor) {
  PSFM_REQUIRE_SHARED_DATA("oxford_corridor/corridor.measurements.txt");
  ExpectCounts("oxford_corridor/corridor.measurements.txt", {11, 737, 4035});
}

TEST(MatrixFormat, ReadsOxfordDinosaurTrimmed) {
  PSFM_REQUIRE_SHARED_DATA("oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt");
  ExpectCounts("oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", {36, 319, 2651});
}

TEST(MatrixFormat, ObservationsCiteTheirXRow) {
  const std::string text = "# two frames\n2 2\n1 nan\n2 nan\n\n3 4\n5 6\n";
  Result<RawTracks> raw = ParseMatrix(text, "m.txt");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->frames.size(), 2u);
  ASSERT_EQ(raw->observations.size(), 3u);
  EXPECT_EQ(raw->observations[0].line, 3);
  EXPECT_EQ(raw->observations[1].line, 6);
  EXPECT_EQ(raw->observations[1].x, 3);
  EXPECT_EQ(raw->observations[1].y, 5);
  EXPECT_EQ(raw->observations[2].track, 1);
  EXPECT_EQ(raw->observations[2].y, 6);
}

TEST(MatrixFormat, AcceptsCommas) {
  Result<RawTracks> raw = ParseMatrix("1,2\n1.5, 2.5\n3,4\n", "m.csv");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->observations.size(), 2u);
  EXPECT_EQ(raw->observations[1].x, 2.5);
}

TEST(MatrixFormat, RoundTripsBitForBit) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  const Tracks tracks =
      ReadAndValidate(SharedDataPath("oxford_house/house.measurements.txt"), nullptr);
  const std::string dir = ::psfm::testing::TempDir("matrix");
  ASSERT_TRUE(WriteMatrix(dir + "/house.txt", tracks).ok());
  const Tracks back = ReadAndValidate(dir + "/house.txt", nullptr);
  ASSERT_EQ(back.num_frames(), tracks.num_frames());
  ASSERT_EQ(back.num_tracks(), tracks.num_tracks());
  ASSERT_EQ(back.num_observations(), tracks.num_observations());
  for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
    const Observation &a = tracks.observation(k), &b = back.observation(k);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.track, b.track);
    EXPECT_EQ(std::memcmp(&a.x, &b.x, sizeof a.x), 0) << k;
    EXPECT_EQ(std::memcmp(&a.y, &b.y, sizeof a.y), 0) << k;
  }
  EXPECT_EQ(back.track_labels(), tracks.track_labels());
}

TEST(MatrixFormat, RoundTripsAwkwardValues) {
  const Tracks tracks(2, 2, {{0.1, 1e-300, 0, 0}, {-0.0, 1.0 / 3.0, 1, 0},
                             {123456789.125, 5e-324, 0, 1}, {-2.5, 1e300, 1, 1}});
  Result<RawTracks> raw = ParseMatrix(FormatMatrix(tracks), "awkward");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  Result<Tracks> back = ValidateTracks(*raw, ValidationOptions(), nullptr);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
    EXPECT_EQ(std::memcmp(&tracks.observation(k).x, &back->observation(k).x, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&tracks.observation(k).y, &back->observation(k).y, sizeof(double)), 0);
  }
}

TEST(MatrixFormat, MalformedFilesNameFileAndLine) {
  EXPECT_TRUE(FailsAt(ParseMatrix("", "m"), "m", 0, "empty"));
  EXPECT_TRUE(FailsAt(ParseMatrix("# only a comment\n\n", "m"), "m", 2, "empty"));
  EXPECT_TRUE(FailsAt(ParseMatrix("2\n1 2\n", "m"), "m", 1, "header"));
  EXPECT_TRUE(FailsAt(ParseMatrix("-2 3\n", "m"), "m", 1, "header"));
  EXPECT_TRUE(FailsAt(ParseMatrix("2 x\n", "m"), "m", 1, "header"));
  // The header lies about the size: refused before anything is allocated by it.
  EXPECT_TRUE(FailsAt(ParseMatrix("1000000000 1000000000\n1 2\n", "m"), "m", 1, "more values"));
  EXPECT_TRUE(FailsAt(ParseMatrix("9223372036854775807 9223372036854775807\n", "m"), "m", 1, ""));
  // Truncated: the message cites the last line there is.
  EXPECT_TRUE(FailsAt(ParseMatrix("2 2\n1 2\n3 4\n5 6\n", "m"), "m", 4, "ends after 3 of 4 rows"));
  EXPECT_TRUE(FailsAt(ParseMatrix("1 3\n1 2 3\n4 5\n", "m"), "m", 3, "has 2 values"));
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 2\n3 abc\n", "m"), "m", 3, "'abc'"));
  // Half missing: the message cites the row with the nan.
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 nan\n3 4\n", "m"), "m", 2, "missing (nan) together"));
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 2\n3 nan\n", "m"), "m", 3, "missing (nan) together"));
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 2\n3 4\n5 6\n", "m"), "m", 4, "unexpected content"));
  // A value too large for a double is not a coordinate (one too small is 0).
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 2\n3 1e999\n", "m"), "m", 3, "'1e999'"));
  EXPECT_TRUE(FailsAt(ParseMatrix("1 2\n1 -25.5e307\n3 4\n", "m"), "m", 2, "'-25.5e307'"));
  Result<RawTracks> tiny = ParseMatrix("1 1\n0.0001e-400\n1\n", "m");
  ASSERT_TRUE(tiny.ok()) << tiny.status().ToString();
  EXPECT_EQ(tiny->observations[0].x, 0.0);
  EXPECT_TRUE(FailsAt(ParseMatrix(std::string("\x01\xff\xfe garbage\0\x02", 14), "m"), "m", 1,
                      "header"));
}

// Found by fuzzing: a size check that multiplied F and N overflowed for F near
// 2^62, and the reader then threw std::length_error instead of failing.
TEST(MatrixFormat, HeaderNearTheInt64RangeIsRefused) {
  EXPECT_TRUE(FailsAt(ParseMatrix("4611686018427387904 1\n1\n2\n", "m"), "m", 1, "more values"));
}

TEST(MatrixFormat, MissingFileIsAnIoError) {
  Result<RawTracks> raw = ReadMatrix("/nonexistent/psfm/m.txt");
  ASSERT_FALSE(raw.ok());
  EXPECT_EQ(raw.status().code(), Status::Code::kIoError);
  EXPECT_NE(raw.status().message().find("/nonexistent/psfm/m.txt"), std::string::npos);
}

}  // namespace
}  // namespace psfm::io
