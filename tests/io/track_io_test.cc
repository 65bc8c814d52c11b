#include "psfm/io/track_io.h"

#include <filesystem>

#include "psfm/core/validation.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

namespace fs = std::filesystem;
using ::psfm::testing::SharedDataPath;
using ::psfm::testing::TempDir;

void Write(const std::string& path, const std::string& text) {
  ASSERT_TRUE(WriteStringToFile(path, text).ok()) << path;
}

std::string Detected(const std::string& path) {
  Result<TrackFormat> format = DetectTrackFormat(path);
  return format.ok() ? ToString(*format) : format.status().ToString();
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

TEST(TrackIo, FormatNamesRoundTrip) {
  for (const char* name : {"auto", "matrix", "oxford", "bal", "blender", "colmap", "colmap-db", "psfm"}) {
    TrackFormat format = TrackFormat::kAuto;
    ASSERT_TRUE(ParseTrackFormat(name, &format)) << name;
    EXPECT_STREQ(ToString(format), name);
  }
  TrackFormat format = TrackFormat::kBal;
  EXPECT_FALSE(ParseTrackFormat("Matrix", &format));
  EXPECT_FALSE(ParseTrackFormat("", &format));
  EXPECT_EQ(format, TrackFormat::kBal);  // untouched
  EXPECT_EQ(TrackFormatNames(), "auto, matrix, oxford, bal, blender, colmap, colmap-db, psfm");
}

// Every track file of the shared data, by the format its name says it has.
TEST(TrackIo, DetectsEveryRealTrackFile) {
  PSFM_REQUIRE_SHARED_DATA("README.md");
  int checked = 0;
  for (const fs::directory_entry& entry :
       fs::recursive_directory_iterator(SharedDataPath(""))) {
    if (!entry.is_regular_file()) continue;
    const std::string path = entry.path().string();
    std::string expected;
    if (EndsWith(path, ".measurements.txt") || EndsWith(path, ".M_true.txt")) expected = "matrix";
    if (EndsWith(path, "nview-corners")) expected = "oxford";
    if (EndsWith(path, ".txt.bz2")) expected = "bal";
    if (EndsWith(path, "_tracks.txt")) expected = "blender";
    if (expected.empty()) continue;
    EXPECT_EQ(Detected(path), expected) << path;
    ++checked;
  }
  // Measured: 99 measurement matrices (5 Oxford sets, 93 Hopkins 155 groups,
  // the mosaic), 4 M_true matrices, 2 Oxford raw sets, 1 BAL, 2 Blender.
  EXPECT_EQ(checked, 108);
}

TEST(TrackIo, ReadsRealFilesByDetection) {
  struct Case {
    const char* relative;
    const char* format;
    std::size_t frames, observations;
  };
  const Case cases[] = {
      {"oxford_house/house.measurements.txt", "matrix", 10, 2846},
      {"oxford_house/raw/2D/house.nview-corners", "oxford", 10, 2846},
      {"oxford_merton1/raw/2D/nview-corners", "oxford", 3, 1675},
      {"bal_ladybug49/problem-49-7776-pre.txt.bz2", "bal", 49, 31843},
      {"blender_tracks/desktop_tracks.txt", "blender", 250, 6085},
      {"blender_tracks/backyard_tracks.txt", "blender", 100, 2399},
  };
  for (const Case& c : cases) {
    if (!::psfm::testing::PathExists(SharedDataPath(c.relative))) continue;
    Result<RawTracks> raw = ReadRawTracks(SharedDataPath(c.relative));
    ASSERT_TRUE(raw.ok()) << c.relative << ": " << raw.status().ToString();
    EXPECT_EQ(raw->format, c.format) << c.relative;
    EXPECT_EQ(raw->frames.size(), c.frames) << c.relative;
    EXPECT_EQ(raw->observations.size(), c.observations) << c.relative;
  }
}

TEST(TrackIo, DetectsWrittenFormats) {
  const std::string dir = TempDir("written");
  const Tracks tracks(3, 2, {{1.5, 2, 0, 0}, {3, 4, 1, 0}, {5, 6, 2, 0}, {7, 8, 0, 1}, {9, 10, 2, 1}});
  for (TrackFormat format : {TrackFormat::kMatrix, TrackFormat::kBlender, TrackFormat::kPsfm}) {
    const std::string path = dir + "/tracks." + ToString(format);
    ASSERT_TRUE(WriteTracks(path, tracks, format).ok()) << ToString(format);
    EXPECT_EQ(Detected(path), ToString(format));
    Result<RawTracks> raw = ReadRawTracks(path);
    ASSERT_TRUE(raw.ok()) << raw.status().ToString();
    Result<Tracks> back = ValidateTracks(*raw, ValidationOptions(), nullptr);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->num_frames(), 3);
    EXPECT_EQ(back->num_observations(), 5);
    EXPECT_EQ(back->observation(4).x, 9);
  }
  // A plain BAL text and a COLMAP folder, by content.
  Write(dir + "/problem.txt", "1 2 2\n0 0 1 2\n0 1 3 4\n0 0 0 0 0 -1 100 0 0\n0 0 1 1 1 1\n");
  EXPECT_EQ(Detected(dir + "/problem.txt"), "bal");
  const std::string model = dir + "/model";
  fs::create_directories(model);
  Write(model + "/cameras.txt", "1 SIMPLE_PINHOLE 10 10 5 5 5\n");
  Write(model + "/images.txt", "1 1 0 0 0 0 0 1 1 a.png\n1 1 7\n2 1 0 0 0 0 0 2 1 b.png\n2 2 7\n");
  Write(model + "/points3D.txt", "7 0 0 1 0 0 0 0 1 0 2 0\n");
  EXPECT_EQ(Detected(model), "colmap");
  EXPECT_EQ(Detected(model + "/images.txt"), "colmap");
  Result<RawTracks> raw = ReadRawTracks(model);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->observations.size(), 2u);
  // An explicit format skips detection, and can be wrong.
  Result<RawTracks> wrong = ReadRawTracks(dir + "/problem.txt", TrackFormat::kPsfm);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("psfm-tracks"), std::string::npos);
}

TEST(TrackIo, UnsureDetectionNamesTheCandidates) {
  const std::string dir = TempDir("unsure");
  // Integer rows, two a line: a 2 x 2 measurement matrix, and also Oxford
  // matches with its corners files beside.
  Write(dir + "/x.nview-corners", "2 2\n1 2\n3 4\n5 6\n7 8\n");
  Write(dir + "/x.000.corners", "1 2\n");
  Result<TrackFormat> both = DetectTrackFormat(dir + "/x.nview-corners");
  ASSERT_FALSE(both.ok());
  EXPECT_NE(both.status().message().find("matrix or oxford"), std::string::npos)
      << both.status().message();
  EXPECT_NE(both.status().message().find("--format"), std::string::npos);

  for (const std::string& junk : {std::string("hello world\n"), std::string(""),
                                  std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10)}) {
    Write(dir + "/junk", junk);
    Result<TrackFormat> none = DetectTrackFormat(dir + "/junk");
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.status().code(), Status::Code::kInvalidInput);
    EXPECT_NE(none.status().message().find(dir + "/junk"), std::string::npos);
    EXPECT_NE(none.status().message().find("--format"), std::string::npos);
  }
  // A file of 3x4 cameras has the shape of complete Blender tracks: not taken for them.
  Write(dir + "/cameras.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  Result<TrackFormat> cameras = DetectTrackFormat(dir + "/cameras.txt");
  ASSERT_FALSE(cameras.ok());
  EXPECT_NE(cameras.status().message().find("could be blender"), std::string::npos);
  EXPECT_EQ(ReadRawTracks(dir + "/cameras.txt", TrackFormat::kBlender)->observations.size(), 6u);

  Result<TrackFormat> folder = DetectTrackFormat(dir);
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.status().message().find("COLMAP"), std::string::npos);
  EXPECT_EQ(DetectTrackFormat(dir + "/absent").status().code(), Status::Code::kIoError);
  EXPECT_EQ(ReadRawTracks(dir + "/absent").status().code(), Status::Code::kIoError);
}

TEST(TrackIo, WritesOnlyWritableFormats) {
  const Tracks tracks(2, 1, {{1, 2, 0, 0}, {3, 4, 1, 0}});
  const std::string dir = TempDir("write");
  for (TrackFormat format : {TrackFormat::kAuto, TrackFormat::kOxford, TrackFormat::kBal,
                             TrackFormat::kColmap}) {
    const Status s = WriteTracks(dir + "/t", tracks, format);
    EXPECT_EQ(s.code(), Status::Code::kUnsupported) << ToString(format);
    EXPECT_NE(s.message().find("matrix, blender, psfm"), std::string::npos) << s.message();
  }
  EXPECT_FALSE(::psfm::testing::PathExists(dir + "/t"));
}

}  // namespace
}  // namespace psfm::io
