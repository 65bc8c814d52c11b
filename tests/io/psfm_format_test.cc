#include "psfm/io/psfm_format.h"

#include <cstring>

#include "psfm/core/validation.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::SharedDataPath;
using ::psfm::testing::TempDir;

// The message of an input error starts with "source:line: " (line 0: "source: ").
::testing::AssertionResult FailsAt(const Result<RawTracks>& result, const std::string& source,
                                   long long line, const std::string& what,
                                   Status::Code code = Status::Code::kInvalidInput) {
  if (result.ok()) return ::testing::AssertionFailure() << "parsed without error";
  const Status& s = result.status();
  const std::string prefix = LocatedMessage(source, line, "");
  if (s.code() != code || s.message().rfind(prefix, 0) != 0 ||
      s.message().find(what) == std::string::npos) {
    return ::testing::AssertionFailure() << "got '" << s.ToString() << "', expected '" << prefix
                                         << "...' mentioning '" << what << "'";
  }
  return ::testing::AssertionSuccess();
}

Tracks Validate(const RawTracks& raw) {
  Result<Tracks> tracks = ValidateTracks(raw, ValidationOptions(), nullptr);
  EXPECT_TRUE(tracks.ok()) << tracks.status().ToString();
  return tracks.ok() ? *tracks : Tracks();
}

void ExpectSameTracks(const Tracks& a, const Tracks& b) {
  ASSERT_EQ(a.num_frames(), b.num_frames());
  ASSERT_EQ(a.num_tracks(), b.num_tracks());
  ASSERT_EQ(a.num_observations(), b.num_observations());
  for (std::int64_t k = 0; k < a.num_observations(); ++k) {
    const Observation &p = a.observation(k), &q = b.observation(k);
    EXPECT_EQ(p.frame, q.frame) << k;
    EXPECT_EQ(p.track, q.track) << k;
    EXPECT_EQ(std::memcmp(&p.x, &q.x, sizeof p.x), 0) << k;
    EXPECT_EQ(std::memcmp(&p.y, &q.y, sizeof p.y), 0) << k;
  }
  EXPECT_EQ(a.track_labels(), b.track_labels());
  for (FrameIndex f = 0; f < a.num_frames(); ++f) {
    EXPECT_EQ(a.frame_info(f).label, b.frame_info(f).label) << f;
    EXPECT_EQ(a.frame_info(f).name, b.frame_info(f).name) << f;
    EXPECT_EQ(a.frame_info(f).width, b.frame_info(f).width) << f;
    EXPECT_EQ(a.frame_info(f).height, b.frame_info(f).height) << f;
  }
}

// Awkward values, sparse labels and names that need escaping.
Tracks AwkwardTracks() {
  RawTracks raw;
  raw.source = "awkward";
  raw.frames = {{17, "left/img 0017.png", 1280, 720, std::nullopt},
                {-3, "  leading and trailing  ", 0, 0, std::nullopt},
                {4000000000000LL, "100% tab\there\nnewline#", 640, 480, std::nullopt},
                {8, "", 0, 0, std::nullopt}};
  const double values[] = {0.1, 1.0 / 3.0, -0.0, 5e-324, 1e300, 123456.789, -2.5e-7, 639.5};
  int v = 0;
  for (std::int64_t track : {-9000000000000000000LL, 5LL, 42LL, 43LL}) {
    for (std::int32_t f = 0; f < 4; ++f) {
      if ((track + f) % 3 == 0) continue;
      raw.observations.push_back({values[v % 8], values[(v + 3) % 8], track, f, 0});
      ++v;
    }
  }
  return Validate(raw);
}

TEST(PsfmFormat, RoundTripsBitForBitWithFrameInfos) {
  const Tracks tracks = AwkwardTracks();
  ASSERT_GT(tracks.num_observations(), 8);
  const std::string path = TempDir("psfm") + "/t.psfm";
  ASSERT_TRUE(WritePsfm(path, tracks).ok());
  Result<RawTracks> raw = ReadPsfm(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "psfm");
  ExpectSameTracks(tracks, Validate(*raw));
}

TEST(PsfmFormat, RoundTripsOxfordHouse) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  Result<RawTracks> raw = ReadMatrix(SharedDataPath("oxford_house/house.measurements.txt"));
  ASSERT_TRUE(raw.ok());
  const Tracks tracks = Validate(*raw);
  Result<RawTracks> back = ParsePsfm(FormatPsfm(tracks), "house.psfm");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameTracks(tracks, Validate(*back));
}

TEST(PsfmFormat, ReadsTheDocumentedExample) {
  const std::string text =
      "# from docs/formats.md\n"
      "psfm-tracks 1\n"
      "frames 3\n"
      "frame 0 17 1280 720 left camera/img 0017.png\n"
      "0 42 639.5 359.25\n"
      "\n"
      "2 42 1.5e2 -3\n"
      "frame 2 30 0 0\n";
  Result<RawTracks> raw = ParsePsfm(text, "ex.psfm");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->frames.size(), 3u);
  EXPECT_EQ(raw->frames[0].label, 17);
  EXPECT_EQ(raw->frames[0].name, "left camera/img 0017.png");
  EXPECT_EQ(raw->frames[0].width, 1280);
  EXPECT_EQ(raw->frames[1].label, 1);  // no frame line: label = index
  EXPECT_EQ(raw->frames[2].label, 30);
  EXPECT_EQ(raw->frames[2].name, "");
  ASSERT_EQ(raw->observations.size(), 2u);
  EXPECT_EQ(raw->observations[1].line, 7);
  EXPECT_EQ(raw->observations[1].x, 150);
  EXPECT_EQ(raw->observations[1].track, 42);
}

TEST(PsfmFormat, MalformedFilesNameFileAndLine) {
  const std::string head = "psfm-tracks 1\nframes 2\n";
  EXPECT_TRUE(FailsAt(ParsePsfm("", "p"), "p", 0, "empty"));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-track 1\n", "p"), "p", 1, "psfm-tracks VERSION"));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 2\n", "p"), "p", 1, "version 2",
                      Status::Code::kUnsupported));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 1\n", "p"), "p", 1, "frames F"));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 1\nframes 0\n", "p"), "p", 2, "frames F"));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 1\nframes -4\n", "p"), "p", 2, "frames F"));
  // The frame count is bounded by the size of the file.
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 1\nframes 1000000000\n0 0 1 2\n", "p"), "p", 2,
                      "more than the"));
  EXPECT_TRUE(FailsAt(ParsePsfm("psfm-tracks 1\nframes 99999999999\n", "p"), "p", 2, "32-bit"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "0 1 2\n", "p"), "p", 3, "found 3 fields"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "0 1 2 3\n2 1 2 3\n", "p"), "p", 4, "frame index 2 outside 0..1"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "-1 1 2 3\n", "p"), "p", 3, "frame index -1"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "0 t 2 3\n", "p"), "p", 3, "track label"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "0 1 2 3x\n", "p"), "p", 3, "'3x'"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 5 10\n", "p"), "p", 3, "frame INDEX LABEL"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 5 10 -1\n", "p"), "p", 3, "WIDTH and HEIGHT"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 5 1 1\n#\nframe 0 6 1 1\n", "p"), "p", 5,
                      "second 'frame' line for frame 0 (first at line 3)"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 5 1 1 bad%2\n", "p"), "p", 3, "escape"));
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 5 1 1\nframe 1 5 1 1\n", "p"), "p", 4,
                      "same label 5"));
  // Frame 1 has label 1 by default, which frame 0 takes explicitly.
  EXPECT_TRUE(FailsAt(ParsePsfm(head + "frame 0 1 0 0\n", "p"), "p", 3, "same label 1"));
  EXPECT_TRUE(FailsAt(ParsePsfm(std::string("\0\0\0\x01psfm", 8), "p"), "p", 1, "psfm-tracks"));
}

TEST(PsfmFormat, NonFiniteValuesAreLeftToValidation) {
  Result<RawTracks> raw = ParsePsfm("psfm-tracks 1\nframes 1\n0 0 nan 1\n", "p");
  ASSERT_TRUE(raw.ok());
  Result<Tracks> tracks = ValidateTracks(*raw, ValidationOptions(), nullptr);
  ASSERT_FALSE(tracks.ok());
  EXPECT_NE(tracks.status().message().find("p:3:"), std::string::npos);
}

}  // namespace
}  // namespace psfm::io
