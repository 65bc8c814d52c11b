#include "psfm/io/oxford_format.h"

#include <cmath>
#include <filesystem>

#include <Eigen/Geometry>

#include "psfm/core/validation.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::SharedDataPath;
using ::psfm::testing::TempDir;

// The message of an input error starts with "source:line: " (line 0: "source: ").
template <typename T>
::testing::AssertionResult FailsAt(const Result<T>& result, const std::string& source,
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

void Write(const std::string& path, const std::string& text) {
  ASSERT_TRUE(WriteStringToFile(path, text).ok()) << path;
}

Tracks Validate(const RawTracks& raw, ValidationSummary* summary) {
  Result<Tracks> tracks = ValidateTracks(raw, ValidationOptions(), summary);
  EXPECT_TRUE(tracks.ok()) << tracks.status().ToString();
  return tracks.ok() ? *tracks : Tracks();
}

// Mean and largest distance between each observation and its ground-truth
// point through its frame's camera: x = P [X; 1], divided by its third coordinate.
void ReprojectionErrors(const RawTracks& raw, double* mean, double* worst) {
  double sum = 0.0;
  *worst = 0.0;
  for (const RawObservation& o : raw.observations) {
    const Vec3 x = raw.ground_truth.cameras[o.frame] *
                   raw.ground_truth.points.col(o.track).homogeneous();
    const double e = (x.hnormalized() - Vec2(o.x, o.y)).norm();
    sum += e;
    *worst = std::max(*worst, e);
  }
  *mean = sum / static_cast<double>(raw.observations.size());
}

TEST(OxfordFormat, ReadsHouseWithGroundTruth) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/raw/2D/house.nview-corners");
  const std::string path = SharedDataPath("oxford_house/raw/2D/house.nview-corners");
  Result<RawTracks> raw = ReadOxford(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "oxford");
  EXPECT_EQ(raw->source, path);
  ASSERT_EQ(raw->frames.size(), 10u);
  EXPECT_EQ(raw->frames[0].name, "house.000");
  EXPECT_EQ(raw->frames[9].name, "house.009");
  EXPECT_EQ(raw->frames[9].label, 9);
  EXPECT_EQ(raw->observations.size(), 2846u);
  // The first line, "21 24 37 ...": corner 21 of house.000.corners.
  EXPECT_EQ(raw->observations[0].line, 1);
  EXPECT_EQ(raw->observations[0].track, 0);

  ValidationSummary summary;
  const Tracks tracks = Validate(*raw, &summary);
  EXPECT_EQ(tracks.num_frames(), 10);
  EXPECT_EQ(tracks.num_tracks(), 672);
  EXPECT_EQ(tracks.num_observations(), 2846);
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();  // measured: nothing dropped

  ASSERT_EQ(raw->ground_truth.cameras.size(), 10u);
  ASSERT_EQ(raw->ground_truth.points.cols(), 672);
  ASSERT_EQ(raw->ground_truth.point_labels.size(), 672u);
  EXPECT_EQ(raw->ground_truth.point_labels[5], 5);
  // house.000.P, first entry; house.p3d, first line.
  EXPECT_DOUBLE_EQ(raw->ground_truth.cameras[0](0, 0), -667.1324398703851557);
  EXPECT_DOUBLE_EQ(raw->ground_truth.points(2, 0), -5.89588);
}

TEST(OxfordFormat, HouseGroundTruthReprojectsOntoItsCorners) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/raw/2D/house.nview-corners");
  Result<RawTracks> raw = ReadOxford(SharedDataPath("oxford_house/raw/2D/house.nview-corners"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  double mean = 0.0, worst = 0.0;
  ReprojectionErrors(*raw, &mean, &worst);
  // Measured: mean 0.3721 px, worst 12.32 px (the outliers the data README mentions).
  EXPECT_NEAR(mean, 0.3721, 0.001);
  EXPECT_NEAR(worst, 12.32, 0.01);
}

TEST(OxfordFormat, ReadsMertonWithGroundTruthBesideTheCorners) {
  PSFM_REQUIRE_SHARED_DATA("oxford_merton1/raw/2D/nview-corners");
  Result<RawTracks> raw = ReadOxford(SharedDataPath("oxford_merton1/raw/2D/nview-corners"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->frames.size(), 3u);
  EXPECT_EQ(raw->frames[0].name, "001");
  EXPECT_EQ(raw->frames[2].name, "003");
  EXPECT_EQ(raw->frames[0].label, 0);
  ValidationSummary summary;
  const Tracks tracks = Validate(*raw, &summary);
  EXPECT_EQ(tracks.num_frames(), 3);
  EXPECT_EQ(tracks.num_tracks(), 717);
  EXPECT_EQ(tracks.num_observations(), 1675);
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();  // measured: nothing dropped

  ASSERT_EQ(raw->ground_truth.cameras.size(), 3u);  // 2D/001.P ...
  ASSERT_EQ(raw->ground_truth.points.cols(), 717);  // 3D/p3d
  double mean = 0.0, worst = 0.0;
  ReprojectionErrors(*raw, &mean, &worst);
  // Measured: mean 0.1388 px, worst 0.4091 px.
  EXPECT_NEAR(mean, 0.1388, 0.001);
  EXPECT_NEAR(worst, 0.4091, 0.001);
}

TEST(OxfordFormat, HouseAgreesWithItsMeasurementMatrix) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/raw/2D/house.nview-corners");
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house.measurements.txt");
  Result<RawTracks> raw = ReadOxford(SharedDataPath("oxford_house/raw/2D/house.nview-corners"));
  Result<RawTracks> matrix = ReadMatrix(SharedDataPath("oxford_house/house.measurements.txt"));
  ASSERT_TRUE(raw.ok() && matrix.ok());
  const Tracks a = Validate(*raw, nullptr), b = Validate(*matrix, nullptr);
  ASSERT_EQ(a.num_observations(), b.num_observations());
  double worst = 0.0;
  for (std::int64_t k = 0; k < a.num_observations(); ++k) {
    ASSERT_EQ(a.observation(k).frame, b.observation(k).frame);
    ASSERT_EQ(a.observation(k).track, b.observation(k).track);
    worst = std::max({worst, std::abs(a.observation(k).x - b.observation(k).x),
                      std::abs(a.observation(k).y - b.observation(k).y)});
  }
  // The matrix is the raw corners as published (same pixel convention).
  EXPECT_EQ(worst, 0.0);
}

// A small set in either naming, to break one file at a time.
struct SmallSet {
  std::string folder, matches;
};

SmallSet WriteSmallSet(const std::string& name, bool merton_naming) {
  SmallSet set;
  set.folder = TempDir(name) + "/2D";
  std::filesystem::create_directories(set.folder);
  std::filesystem::create_directories(set.folder + "/../3D");
  const std::string prefix = merton_naming ? "" : "set.";
  const int first = merton_naming ? 1 : 0;
  set.matches = set.folder + "/" + prefix + "nview-corners";
  Write(set.matches, "0 * 1\n1 0 *\n\n* 1 0\n");
  for (int v = 0; v < 3; ++v) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "%s%03d", prefix.c_str(), first + v);
    Write(set.folder + "/" + stem + ".corners",
          std::to_string(10 * v) + " 1.5\n" + std::to_string(10 * v + 1) + " 2.5\n");
  }
  return set;
}

TEST(OxfordFormat, ReadsBothNamingsOfASmallSet) {
  for (bool merton : {false, true}) {
    const SmallSet set = WriteSmallSet(merton ? "merton" : "house", merton);
    Result<RawTracks> raw = ReadOxford(set.matches);
    ASSERT_TRUE(raw.ok()) << raw.status().ToString();
    EXPECT_EQ(raw->frames[1].name, merton ? "002" : "set.001");
    ASSERT_EQ(raw->observations.size(), 6u);
    // Line 4 (after a blank line) is the third content line: track 2.
    const RawObservation& last = raw->observations.back();
    EXPECT_EQ(last.track, 2);
    EXPECT_EQ(last.line, 4);
    EXPECT_EQ(last.frame, 2);
    EXPECT_EQ(last.x, 20);
    EXPECT_EQ(last.y, 1.5);
    EXPECT_FALSE(raw->ground_truth.has_cameras());
    EXPECT_FALSE(raw->ground_truth.has_points());
  }
}

TEST(OxfordFormat, MalformedMatchesNameTheLine) {
  const SmallSet set = WriteSmallSet("bad", false);
  auto read_with = [&](const std::string& text) {
    Write(set.matches, text);
    return ReadOxford(set.matches);
  };
  const std::string& m = set.matches;
  EXPECT_TRUE(FailsAt(read_with(""), m, 0, "empty"));
  EXPECT_TRUE(FailsAt(read_with("0 * 1\n1 0\n"), m, 2, "has 2 fields, line 1 has 3"));
  EXPECT_TRUE(FailsAt(read_with("0 * 1\n0 x 1\n"), m, 2, "view 1: expected a corner index or '*'"));
  EXPECT_TRUE(FailsAt(read_with("0 * 1\n0 -1 1\n"), m, 2, "negative corner index -1"));
  EXPECT_TRUE(FailsAt(read_with("0 * 1\n# c\n0 2 1\n"), m, 3, "view 1: corner 2 does not exist"));
  EXPECT_TRUE(FailsAt(read_with("0 * 99999999999999999999\n"), m, 1, "view 2"));
  EXPECT_TRUE(FailsAt(read_with("0 * 1 0\n"), m, 1, "corners file of view 3 is missing"));
  EXPECT_TRUE(FailsAt(read_with(std::string("\x7f\x45\x4c\x46\x02\x01\x01\0\0", 9)), m, 1,
                      "view 0"));
}

TEST(OxfordFormat, MalformedCornersNameTheirFileAndLine) {
  const SmallSet set = WriteSmallSet("corners", false);
  const std::string corners = set.folder + "/set.001.corners";
  Write(corners, "1 2\n3 abc\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), corners, 2, "'abc'"));
  Write(corners, "1 2\n3\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), corners, 2, "found 1 fields"));
}

TEST(OxfordFormat, GroundTruthCoversAllViewsOrNone) {
  const SmallSet set = WriteSmallSet("truth", false);
  const std::string three_d = set.folder + "/../3D/";
  const std::string P = "1 0 0 0\n0 1 0 0\n0 0 1 1\n";
  Write(three_d + "set.000.P", P);
  Write(three_d + "set.001.P", P);
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), three_d + "set.002.P", 0, "all views or none"));
  Write(three_d + "set.002.P", "1 0 0 0\n0 1 0 0\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), three_d + "set.002.P", 0, "found 2"));
  Write(three_d + "set.002.P", "1 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0 1\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), three_d + "set.002.P", 4, "found 4"));
  Write(three_d + "set.002.P", P);
  Write(three_d + "set.p3d", "1 2 3\n4 5 6\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), three_d + "set.p3d", 0, "2 points for the 3 lines"));
  Write(three_d + "set.p3d", "1 2 3\n4 5 6\n7 8\n");
  EXPECT_TRUE(FailsAt(ReadOxford(set.matches), three_d + "set.p3d", 3, "found 2 fields"));
  Write(three_d + "set.p3d", "1 2 3\n4 5 6\n7 8 9\n");
  Result<RawTracks> raw = ReadOxford(set.matches);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->ground_truth.cameras.size(), 3u);
  EXPECT_EQ(raw->ground_truth.cameras[2](2, 3), 1.0);
  EXPECT_EQ(raw->ground_truth.points(1, 2), 8.0);
}

TEST(OxfordFormat, NeedsItsFilesBeside) {
  const std::string dir = TempDir("alone");
  Write(dir + "/matches.txt", "0 1\n");
  EXPECT_TRUE(FailsAt(ReadOxford(dir + "/matches.txt"), dir + "/matches.txt", 0, "nview-corners"));
  EXPECT_FALSE(HasOxfordViewFiles(dir + "/matches.txt"));
  Write(dir + "/x.nview-corners", "0 1\n");
  EXPECT_TRUE(FailsAt(ReadOxford(dir + "/x.nview-corners"), dir + "/x.nview-corners", 0,
                      "x.000.corners", Status::Code::kIoError));
  EXPECT_FALSE(HasOxfordViewFiles(dir + "/x.nview-corners"));
}

TEST(OxfordFormat, ParsersTakeTextDirectly) {
  Result<OxfordMatches> m = ParseOxfordMatches("1 *\n* 0\n", "n");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->num_views, 2);
  EXPECT_EQ(m->corner(0, 1), -1);
  EXPECT_EQ(m->corner(1, 1), 0);
  Result<OxfordCorners> c = ParseOxfordCorners("1 2\n3 4\n", "c");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->size(), 2);
  EXPECT_TRUE(FailsAt(ParseOxfordCamera("", "p"), "p", 0, "found 0"));
  EXPECT_TRUE(FailsAt(ParseOxfordPoints("1 2 nope\n", "x"), "x", 1, "'nope'"));
  // Views without corners files.
  EXPECT_TRUE(FailsAt(AssembleOxford(*m, {}, "n"), "n", 1, "0 corners files"));
}

}  // namespace
}  // namespace psfm::io
