#include "psfm/io/colmap_writer.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "psfm/core/validation.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/colmap_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

// A metric scene observed exactly: 5 frames looking at a unit ball from about
// 8 units, 40 tracks, track j missing in frame j % 5 when j % 3 == 0, and
// tracks 7 and 20 without a point.
struct MetricScene {
  std::vector<Mat3> K, R;
  std::vector<Vec3> t;
  Points3 points;
  Tracks tracks;
  std::vector<RadialDistortion> lenses;  // with_lenses: one per frame
};
constexpr int kFrames = 5, kTracks = 40, kUntriangulated = 2;

// with_lenses: frames 1 and 3 see through a lens about their principal point
// (k1 −0.15, k2 0.02, and k1 0.05 alone; ρ in half-diagonals of 640 × 480),
// with square pixels, so that COLMAP's RADIAL and SIMPLE_RADIAL hold them.
MetricScene MakeMetricScene(bool with_lenses = false) {
  std::uniform_real_distribution<double> u(-1, 1);
  MetricScene s;
  for (int f = 0; f < kFrames; ++f) {
    const double a = 0.15 * (f - 2);
    const Vec3 centre(8 * std::sin(a), 0.3 * u(testing::Rng()), -8 * std::cos(a));
    const Vec3 z = (-centre).normalized();
    const Vec3 x = Vec3::UnitY().cross(z).normalized();
    const Vec3 y = z.cross(x);
    Mat3 R;
    R << x.transpose(), y.transpose(), z.transpose();
    Mat3 K;
    K << 700 + 10 * f, 0, 319.5 + f, 0, 690 + 10 * f, 239.5 - f, 0, 0, 1;
    RadialDistortion lens;
    if (with_lenses && (f == 1 || f == 3)) {
      K(1, 1) = K(0, 0);
      lens.centre = Vec2(K(0, 2), K(1, 2));
      lens.unit = 400;
      lens.k1 = f == 1 ? -0.15 : 0.05;
      lens.k2 = f == 1 ? 0.02 : 0.0;
    }
    if (with_lenses) s.lenses.push_back(lens);
    s.K.push_back(K);
    s.R.push_back(R);
    s.t.push_back(-R * centre);
  }
  s.points.resize(3, kTracks);
  for (int j = 0; j < kTracks; ++j) {
    s.points.col(j) = 0.6 * Vec3(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()));
  }
  std::vector<Observation> obs;
  for (int f = 0; f < kFrames; ++f) {
    for (int j = 0; j < kTracks; ++j) {
      if (j % 3 == 0 && j % kFrames == f) continue;
      const Vec3 x = s.K[f] * (s.R[f] * s.points.col(j) + s.t[f]);
      Vec2 seen = x.head<2>() / x(2);
      if (with_lenses) seen = Distort(s.lenses[f], seen);
      obs.push_back({seen.x(), seen.y(), f, j});
    }
  }
  s.tracks = Tracks(kFrames, kTracks, obs);
  std::vector<FrameInfo> frames(kFrames);
  for (int f = 0; f < kFrames; ++f) frames[f].label = 10 + f;
  frames[0].name = "view_000.png";
  frames[0].width = 640;
  frames[0].height = 480;
  frames[3].name = "img/003.jpg";
  s.tracks.set_frame_infos(frames);
  s.points.col(7).setConstant(std::numeric_limits<double>::quiet_NaN());
  s.points(1, 20) = std::numeric_limits<double>::infinity();
  return s;
}

// The lines of a model file that are not comments.
std::vector<std::string> ContentLines(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  EXPECT_TRUE(text.ok()) << text.status().ToString();
  std::vector<std::string> lines;
  std::istringstream in(*text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '#') lines.push_back(line);
  }
  return lines;
}

void ExpectRoundTrip(const MetricScene& s, const std::string& dir) {
  ColmapWriteSummary summary;
  const Status written = WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points, &summary,
                                          s.lenses.empty() ? nullptr : &s.lenses);
  ASSERT_TRUE(written.ok()) << written.ToString();
  EXPECT_EQ(summary.radial_cameras, s.lenses.empty() ? 0 : 2);
  EXPECT_LT(summary.max_lens_mismatch_px, 1e-9);
  EXPECT_EQ(summary.images, kFrames);
  EXPECT_EQ(summary.points, kTracks - kUntriangulated);
  EXPECT_EQ(summary.observations, s.tracks.num_observations());
  EXPECT_EQ(summary.untriangulated_observations,
            s.tracks.track_length(7) + s.tracks.track_length(20));
  EXPECT_EQ(summary.max_relative_skew, 0.0);

  Result<RawTracks> raw = ReadColmap(dir);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->frames.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(raw->frames[0].name, "view_000.png");
  EXPECT_EQ(raw->frames[1].name, "frame_11");
  EXPECT_EQ(raw->frames[3].name, "img/003.jpg");
  EXPECT_EQ(raw->frames[0].width, 640);
  EXPECT_EQ(raw->frames[0].height, 480);
  // Sizes of the other frames: the observations' extent in COLMAP's pixels.
  for (int f = 1; f < kFrames; ++f) {
    double max_x = 0, max_y = 0;
    for (const Observation& o : s.tracks.frame_observations(f)) {
      max_x = std::max(max_x, o.x + 0.5);
      max_y = std::max(max_y, o.y + 0.5);
    }
    EXPECT_EQ(raw->frames[f].width, static_cast<int>(std::floor(max_x)) + 1) << f;
    EXPECT_EQ(raw->frames[f].height, static_cast<int>(std::floor(max_y)) + 1) << f;
  }

  // The observations of the triangulated tracks come back (the reader skips
  // POINT3D_ID -1), labelled t + 1.
  std::map<std::pair<int, std::int64_t>, Vec2> read;
  for (const RawObservation& o : raw->observations) read[{o.frame, o.track}] = Vec2(o.x, o.y);
  std::int64_t expected = 0;
  for (const Observation& o : s.tracks.observations()) {
    if (o.track == 7 || o.track == 20) {
      EXPECT_EQ(read.count({o.frame, o.track + 1}), 0u);
      continue;
    }
    ++expected;
    const auto it = read.find({o.frame, o.track + 1});
    ASSERT_NE(it, read.end()) << "frame " << o.frame << " track " << o.track;
    EXPECT_NEAR(it->second.x(), o.x, 1e-12 * std::abs(o.x) + 1e-12);
    EXPECT_NEAR(it->second.y(), o.y, 1e-12 * std::abs(o.y) + 1e-12);
  }
  EXPECT_EQ(static_cast<std::int64_t>(raw->observations.size()), expected);

  // The lenses come back as each frame's: the same distortion everywhere.
  for (int f = 0; f < kFrames; ++f) {
    const bool lens = !s.lenses.empty() && !s.lenses[f].IsIdentity();
    ASSERT_EQ(raw->frames[f].lens.has_value(), lens) << f;
    if (!lens) continue;
    for (const Vec2& x : {Vec2(10, 20), Vec2(600, 400), Vec2(320, 100)}) {
      EXPECT_LT((Distort(*raw->frames[f].lens, x) - Distort(s.lenses[f], x)).norm(), 1e-9) << f;
    }
  }
  if (!s.lenses.empty()) {
    const std::vector<std::string> cameras = ContentLines(dir + "/cameras.txt");
    EXPECT_EQ(cameras[1].substr(0, 9), "2 RADIAL ");
    EXPECT_EQ(cameras[3].substr(0, 16), "4 SIMPLE_RADIAL ");
    EXPECT_EQ(cameras[0].substr(0, 10), "1 PINHOLE ");
  }

  // Ground truth: K [R | t], the 0.5 shift undone by the reader.
  ASSERT_EQ(raw->ground_truth.cameras.size(), static_cast<std::size_t>(kFrames));
  for (int f = 0; f < kFrames; ++f) {
    Mat34 Rt;
    Rt << s.R[f], s.t[f];
    const Mat34 P = s.K[f] * Rt;
    EXPECT_LT((raw->ground_truth.cameras[f] - P).norm(), 1e-9 * P.norm()) << f;
  }
  ASSERT_EQ(raw->ground_truth.points.cols(), kTracks - kUntriangulated);
  for (Eigen::Index k = 0; k < raw->ground_truth.points.cols(); ++k) {
    const std::int64_t j = raw->ground_truth.point_labels[k] - 1;
    EXPECT_EQ(raw->ground_truth.points.col(k), s.points.col(j));
  }
}

TEST(ColmapWriter, RoundTripsThroughTheReader) {
  const MetricScene s = MakeMetricScene();
  ExpectRoundTrip(s, testing::TempDir("colmap_writer") + "/a/b/model");
}

// Writes the model that the ctest `io_pycolmap_open` opens with pycolmap
// (tests/io/pycolmap_open.py) into $PSFM_COLMAP_MODEL_DIR, when set.
TEST(ColmapWriter, WritesAModelForPycolmap) {
  const char* dir = std::getenv("PSFM_COLMAP_MODEL_DIR");
  const MetricScene s = MakeMetricScene(/*with_lenses=*/true);
  ExpectRoundTrip(s, dir ? std::string(dir) : testing::TempDir("pycolmap_model"));
}

TEST(ColmapWriter, ErrorIsTheMeanReprojectionErrorInPixels) {
  MetricScene s = MakeMetricScene();
  // Track 4 (seen in all 5 frames) gets one observation off by (3, 4) px.
  std::vector<Observation> obs(s.tracks.observations().begin(), s.tracks.observations().end());
  for (Observation& o : obs) {
    if (o.track == 4 && o.frame == 2) {
      o.x += 3.0;
      o.y += 4.0;
    }
  }
  const std::vector<FrameInfo> frames = s.tracks.frame_infos();
  s.tracks = Tracks(kFrames, kTracks, obs);
  s.tracks.set_frame_infos(frames);
  ASSERT_EQ(s.tracks.track_length(4), 5);
  const std::string dir = testing::TempDir("colmap_error");
  ASSERT_TRUE(WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points).ok());
  const std::vector<std::string> lines = ContentLines(dir + "/points3D.txt");
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTracks - kUntriangulated));
  int checked = 0;
  for (const std::string& line : lines) {
    std::istringstream in(line);
    long id;
    double x, y, z, error;
    int r, g, b;
    in >> id >> x >> y >> z >> r >> g >> b >> error;
    EXPECT_EQ(r, 128);
    EXPECT_EQ(g, 128);
    EXPECT_EQ(b, 128);
    if (id == 5) {
      EXPECT_NEAR(error, 5.0 / 5, 1e-9);
      ++checked;
    } else {
      EXPECT_LT(error, 1e-9) << line;
    }
    // The TRACK lists the observations of the track: as many as its length.
    int pairs = 0;
    long image, index;
    while (in >> image >> index) ++pairs;
    EXPECT_EQ(pairs, s.tracks.track_length(static_cast<TrackIndex>(id - 1)));
  }
  EXPECT_EQ(checked, 1);
}

TEST(ColmapWriter, ScalesKAndDropsAndReportsSkew) {
  MetricScene s = MakeMetricScene();
  s.K[1] *= 2.0;  // K(2,2) = 2: scaled back
  s.K[2](0, 1) = 0.7;
  const std::string dir = testing::TempDir("colmap_skew");
  ColmapWriteSummary summary;
  ASSERT_TRUE(WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points, &summary).ok());
  EXPECT_NEAR(summary.max_relative_skew, 0.7 / s.K[2](0, 0), 1e-15);
  const std::vector<std::string> lines = ContentLines(dir + "/cameras.txt");
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(lines[0], "1 PINHOLE 640 480 700 690 320 240");
  EXPECT_THAT(lines[1], ::testing::EndsWith(" 710 700 321 239"));
}

TEST(ColmapWriter, RefusesWhatAPinholeModelCannotHold) {
  const MetricScene good = MakeMetricScene();
  const std::string dir = testing::TempDir("colmap_refused");
  auto write = [&](const MetricScene& s) {
    return WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points);
  };
  MetricScene s = good;
  s.R[3] *= 1.01;
  Status st = write(s);
  EXPECT_EQ(st.code(), Status::Code::kInvalidInput);
  EXPECT_EQ(st.message(), "COLMAP model: frame 3: R is not a rotation");
  s = good;
  s.R[2] = -s.R[2];  // det -1
  EXPECT_EQ(write(s).message(), "COLMAP model: frame 2: R is not a rotation");
  s = good;
  s.K[1](2, 0) = 0.1;
  EXPECT_EQ(write(s).message(), "COLMAP model: frame 1: K must be upper triangular");
  s = good;
  s.K[0](1, 1) = -5;
  EXPECT_EQ(write(s).message(), "COLMAP model: frame 0: K must have positive focal lengths");
  s = good;
  s.t[4](0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(write(s).message(), "COLMAP model: frame 4: t is not finite");
  s = good;
  std::vector<FrameInfo> frames = s.tracks.frame_infos();
  frames[2].name = "view_000.png";
  s.tracks.set_frame_infos(frames);
  EXPECT_THAT(write(s).message(), ::testing::HasSubstr("frame 2: the image name 'view_000.png'"));
  frames[2].name = "view 000.png";  // becomes view_000.png: the same name again
  s.tracks.set_frame_infos(frames);
  EXPECT_THAT(write(s).message(), ::testing::HasSubstr("frame 2: the image name 'view_000.png'"));
  frames[2].name = "a\nb";
  s.tracks.set_frame_infos(frames);
  EXPECT_THAT(write(s).message(), ::testing::HasSubstr("line break"));
  // Nothing was written by the refused calls.
  EXPECT_FALSE(FileExists(dir + "/cameras.txt"));

  // A folder that cannot be created: IoError.
  const std::string file = dir + "/plain_file";
  ASSERT_TRUE(WriteStringToFile(file, "x").ok());
  st = WriteColmapModel(file + "/model", good.tracks, good.K, good.R, good.t, good.points);
  EXPECT_EQ(st.code(), Status::Code::kIoError) << st.ToString();
}

TEST(ColmapWriter, ReplacesBlanksInNames) {
  MetricScene s = MakeMetricScene();
  std::vector<FrameInfo> frames = s.tracks.frame_infos();
  frames[1].name = "left camera\timg 1.png";
  s.tracks.set_frame_infos(frames);
  const std::string dir = testing::TempDir("colmap_names");
  ColmapWriteSummary summary;
  ASSERT_TRUE(WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points, &summary).ok());
  EXPECT_EQ(summary.renamed_images, 1);
  Result<RawTracks> raw = ReadColmap(dir);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->frames[1].name, "left_camera_img_1.png");
}

TEST(ColmapWriter, KeepsTheInputsImageAndCameraIds) {
  MetricScene s = MakeMetricScene();
  // Frames 0 and 2 of input camera 7 came out with one K; frames 1 and 3 of
  // input camera 2 with two; frame 4 had no camera id.
  s.K[2] = s.K[0];
  std::vector<FrameInfo> frames = s.tracks.frame_infos();
  for (int f = 0; f < kFrames; ++f) {
    frames[f].name = "img" + std::to_string(f) + ".png";
    frames[f].width = 640;
    frames[f].height = 480;
  }
  const std::int64_t input_camera[kFrames] = {7, 2, 7, 2, -1};
  for (int f = 0; f < kFrames; ++f) frames[f].camera_id = input_camera[f];
  s.tracks.set_frame_infos(frames);
  const std::string dir = testing::TempDir("colmap_ids");
  ColmapWriteSummary summary;
  ASSERT_TRUE(WriteColmapModel(dir, s.tracks, s.K, s.R, s.t, s.points, &summary).ok());
  EXPECT_EQ(summary.cameras, 4);  // 7, and 8, 9, 10 for frames 1, 3, 4
  Result<RawTracks> raw = ReadColmap(dir);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  const std::int64_t written_camera[kFrames] = {7, 8, 7, 9, 10};
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_EQ(raw->frames[f].label, 10 + f);  // the labels, not f + 1
    EXPECT_EQ(raw->frames[f].camera_id, written_camera[f]) << f;
  }
  // Labels that cannot be image ids (0, repeated) give f + 1.
  frames[0].label = 0;
  s.tracks.set_frame_infos(frames);
  const std::string renumbered = testing::TempDir("colmap_ids_renumbered");
  ASSERT_TRUE(WriteColmapModel(renumbered, s.tracks, s.K, s.R, s.t, s.points).ok());
  raw = ReadColmap(renumbered);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  for (int f = 0; f < kFrames; ++f) EXPECT_EQ(raw->frames[f].label, f + 1);
}

TEST(ColmapWriter, CountsThatDifferAreMisuse) {
  const MetricScene s = MakeMetricScene();
  std::vector<Mat3> K(s.K.begin(), s.K.end() - 1);
  EXPECT_THROW(WriteColmapModel(testing::TempDir("colmap_misuse"), s.tracks, K, s.R, s.t, s.points),
               UsageError);
  EXPECT_THROW(WriteColmapModel(testing::TempDir("colmap_misuse"), s.tracks, s.K, s.R, s.t,
                                s.points.leftCols(3)),
               UsageError);
}

}  // namespace
}  // namespace psfm::io
