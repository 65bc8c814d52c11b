#include "psfm/io/colmap_database.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "psfm/core/validation.h"
#include "psfm/io/colmap_database_writer.h"
#include "psfm/io/text_input.h"
#include "psfm/io/track_io.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::TempDir;
namespace fs = std::filesystem;

// A small scene's tracks, with frame sizes, some missing data.
Tracks SceneTracks() {
  RingSceneOptions options;
  options.num_frames = 8;
  options.num_tracks = 60;
  options.visible_fraction = 0.6;
  options.visibility = RingVisibility::kTrackerLifetime;
  return MakeRingScene(options, 3).tracks;
}

std::string WriteDatabase(const std::string& name, const ColmapDatabaseContents& contents) {
  const std::string path = TempDir("colmap_database") + "/" + name + ".db";
  fs::remove(path);
  const Status s = WriteColmapDatabase(path, contents);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return path;
}

// Runs SQL on a database the test wrote (to break it on purpose).
void Execute(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db) << " in " << sql;
  sqlite3_close(db);
}

std::int64_t Count(const RawTracks& raw, const std::string& name) {
  for (const auto& [n, value] : raw.reader_counts) {
    if (n == name) return value;
  }
  ADD_FAILURE() << "no reader count " << name;
  return -1;
}

// Each track as its set of (frame, keypoint): the keypoint is the index, in
// its frame of `truth`, of the observation nearest to it (the database keeps
// float32 pixels).
std::set<std::set<std::pair<int, int>>> Partition(const Tracks& tracks, const Tracks& truth) {
  std::set<std::set<std::pair<int, int>>> out;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    std::set<std::pair<int, int>> track;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Observation& o = tracks.observation(k);
      const auto frame = truth.frame_observations(o.frame);
      int nearest = -1;
      double best = 1e-3;
      for (std::size_t i = 0; i < frame.size(); ++i) {
        const double d = std::hypot(frame[i].x - o.x, frame[i].y - o.y);
        if (d < best) {
          best = d;
          nearest = static_cast<int>(i);
        }
      }
      track.emplace(o.frame, nearest);
    }
    out.insert(track);
  }
  return out;
}

Tracks Validate(const RawTracks& raw) {
  ValidationSummary summary;
  Result<Tracks> tracks = ValidateTracks(raw, ValidationOptions(), &summary);
  EXPECT_TRUE(tracks.ok()) << tracks.status().ToString();
  return tracks.ok() ? *tracks : Tracks();
}

TEST(ColmapDatabase, ReadsBackTheTracksItsMatchesMake) {
  const Tracks truth = SceneTracks();
  const std::string path = WriteDatabase("round_trip", ColmapDatabaseFromTracks(truth, 600.0));
  EXPECT_EQ(*DetectTrackFormat(path), TrackFormat::kColmapDb);
  Result<RawTracks> raw = ReadRawTracks(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "colmap-db");
  ASSERT_EQ(raw->frames.size(), static_cast<std::size_t>(truth.num_frames()));
  for (std::size_t f = 0; f < raw->frames.size(); ++f) {
    EXPECT_EQ(raw->frames[f].label, static_cast<std::int64_t>(f) + 1);
    EXPECT_EQ(raw->frames[f].camera_id, static_cast<std::int64_t>(f) + 1);
    EXPECT_EQ(raw->frames[f].width, truth.frame_info(static_cast<FrameIndex>(f)).width);
    EXPECT_EQ(raw->frames[f].focal_prior, 0.0);  // prior_focal_length = 0: a guess
  }
  EXPECT_EQ(Count(*raw, "conflicting_tracks"), 0);
  EXPECT_EQ(Count(*raw, "refused_matches"), 0);
  const Tracks tracks = Validate(*raw);
  EXPECT_EQ(tracks.num_observations(), truth.num_observations());
  EXPECT_EQ(Partition(tracks, truth), Partition(truth, truth));

  // The same from the bytes, and the file untouched by reading.
  const Result<std::string> bytes = ReadFileToString(path);
  ASSERT_TRUE(bytes.ok());
  Result<RawTracks> parsed = ParseColmapDatabase(*bytes, "bytes");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(Partition(Validate(*parsed), truth), Partition(tracks, truth));
  EXPECT_EQ(*ReadFileToString(path), *bytes);
}

TEST(ColmapDatabase, SplitsOrDropsATrackThatReachesTwoKeypointsOfOneImage) {
  const Tracks truth = SceneTracks();
  ColmapDatabaseContents contents = ColmapDatabaseFromTracks(truth, 600.0);
  // A false match of image 1's first keypoint with image 2's first, where
  // they are not one track: its component then reaches two keypoints of
  // image 1 or 2 (both tracks are longer than one pair).
  ColmapDatabaseContents::Pair& pair = contents.pairs.front();
  ASSERT_EQ(pair.image_id1, 1);
  ASSERT_EQ(pair.image_id2, 2);
  std::uint32_t a = 0, b = 0;
  for (const auto& m : pair.matches) {
    if (m.first == 0) b = m.second;
  }
  const std::uint32_t false_b = b == 0 ? 1 : 0;
  pair.matches.emplace_back(a, false_b);
  const std::string path = WriteDatabase("conflict", contents);

  ColmapDatabaseOptions split;
  Result<RawTracks> kept = ReadColmapDatabase(path, split);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  EXPECT_EQ(Count(*kept, "refused_matches"), 1);
  EXPECT_EQ(Count(*kept, "conflicting_tracks"), 0);
  EXPECT_EQ(Partition(Validate(*kept), truth), Partition(truth, truth));

  ColmapDatabaseOptions drop;
  drop.conflicts = ColmapDatabaseOptions::Conflicts::kDrop;
  Result<RawTracks> dropped = ReadColmapDatabase(path, drop);
  ASSERT_TRUE(dropped.ok()) << dropped.status().ToString();
  EXPECT_EQ(Count(*dropped, "conflicting_tracks"), 1);
  const Tracks rest = Validate(*dropped);
  EXPECT_EQ(rest.num_tracks(), truth.num_tracks() - 2);
  EXPECT_EQ(rest.num_observations() + Count(*dropped, "conflicting_observations"),
            truth.num_observations());
}

TEST(ColmapDatabase, RawMatchesAreReadOnRequest) {
  const Tracks truth = SceneTracks();
  ColmapDatabaseContents contents = ColmapDatabaseFromTracks(truth, 600.0);
  for (auto& pair : contents.pairs) pair.verified = false;
  const std::string path = WriteDatabase("raw_only", contents);
  Execute(path, "DROP TABLE two_view_geometries");
  Result<RawTracks> verified = ReadColmapDatabase(path);
  ASSERT_FALSE(verified.ok());
  EXPECT_NE(verified.status().message().find("--matches raw"), std::string::npos)
      << verified.status().message();
  ColmapDatabaseOptions raw_matches;
  raw_matches.matches = ColmapDatabaseOptions::Matches::kRaw;
  Result<RawTracks> raw = ReadColmapDatabase(path, raw_matches);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(Partition(Validate(*raw), truth), Partition(truth, truth));
}

TEST(ColmapDatabase, KeepsCameraIdsPriorsAndLenses) {
  ColmapDatabaseContents contents = ColmapDatabaseFromTracks(SceneTracks(), 600.0);
  // Two physical cameras: a RADIAL one with a known focal length for the odd
  // images, the first SIMPLE_PINHOLE for the even ones.
  contents.cameras.resize(2);
  contents.cameras[1] = {2, 3, 640, 480, {700.0, 320.5, 240.5, -0.1, 0.01}, true};
  for (auto& image : contents.images) image.camera_id = image.id % 2 == 1 ? 2 : 1;
  const std::string path = WriteDatabase("cameras", contents);
  Result<RawTracks> raw = ReadColmapDatabase(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  for (const FrameInfo& frame : raw->frames) {
    const bool radial = frame.label % 2 == 1;
    EXPECT_EQ(frame.camera_id, radial ? 2 : 1);
    EXPECT_EQ(frame.focal_prior, radial ? 700.0 : 0.0);
    ASSERT_EQ(frame.lens.has_value(), radial);
    if (radial) {
      EXPECT_EQ(frame.lens->centre, Vec2(320.0, 240.0));
      EXPECT_EQ(frame.lens->unit, 700.0);
      EXPECT_EQ(frame.lens->k1, -0.1);
      EXPECT_EQ(frame.lens->k2, 0.01);
      EXPECT_EQ(frame.width, 640);
    }
  }
}

// The message names the problem; `what` is a part of it.
void ExpectRefused(const std::string& path, const std::string& what) {
  Result<RawTracks> raw = ReadColmapDatabase(path);
  ASSERT_FALSE(raw.ok()) << "read " << path << " without error";
  EXPECT_EQ(raw.status().message().rfind(path, 0), 0u) << raw.status().message();
  EXPECT_NE(raw.status().message().find(what), std::string::npos)
      << "'" << raw.status().message() << "' does not mention '" << what << "'";
}

TEST(ColmapDatabase, RefusesWhatIsNotAColmapDatabase) {
  const std::string dir = TempDir("colmap_database");
  const std::string text = dir + "/not_sqlite.db";
  ASSERT_TRUE(WriteStringToFile(text, "2 3\n1 2 3\n").ok());
  ExpectRefused(text, "not an SQLite database");
  ExpectRefused(dir + "/absent.db", "cannot open");

  const std::string base = WriteDatabase("base", ColmapDatabaseFromTracks(SceneTracks(), 600.0));
  auto broken = [&](const std::string& name, const std::string& sql) {
    const std::string path = dir + "/" + name + ".db";
    fs::remove(path);
    fs::copy_file(base, path);
    Execute(path, sql);
    return path;
  };
  ExpectRefused(broken("no_images", "DROP TABLE images"), "no table 'images'");
  ExpectRefused(broken("no_keypoints", "DROP TABLE keypoints"), "no table 'keypoints'");
  ExpectRefused(broken("short_blob", "UPDATE keypoints SET rows = rows + 1 WHERE image_id = 3"),
                "keypoints of image 3 (frame_2.png): its data blob holds");
  ExpectRefused(broken("camera", "UPDATE images SET camera_id = 99 WHERE image_id = 2"),
                "camera_id 99 is not in table 'cameras'");
  ExpectRefused(broken("params", "UPDATE cameras SET params = zeroblob(8) WHERE camera_id = 4"),
                "camera 4: SIMPLE_PINHOLE takes 3 float64 parameters");
  ExpectRefused(broken("model", "UPDATE cameras SET model = 7 WHERE camera_id = 1"),
                "camera model 7 is not supported");
  ExpectRefused(broken("pair", "UPDATE two_view_geometries SET pair_id = pair_id + 1000 WHERE "
                               "pair_id = (SELECT MIN(pair_id) FROM two_view_geometries)"),
                "are not two images of table 'images'");
  ExpectRefused(broken("keypoint_index",
                       "UPDATE keypoints SET rows = 1, data = substr(data, 1, 8) WHERE image_id = 1"),
                "does not exist");
  ExpectRefused(broken("stray_keypoints", "INSERT INTO keypoints VALUES (77, 0, 2, NULL)"),
                "keypoints of image_id 77, which is not in table 'images'");
}

}  // namespace
}  // namespace psfm::io
