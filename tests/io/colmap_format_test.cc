#include "psfm/io/colmap_format.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "psfm/core/validation.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::Rng;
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

// A model made from known cameras: its 2D points are COLMAP's projections
// (pixel centres at half-integers) of its 3D points.
struct Model {
  std::string cameras, images, points3d;
  // What the reader should make of it, in psfm's pixel convention.
  std::vector<std::int64_t> image_ids;  // sorted
  std::int64_t observations = 0;
};

Model MakeModel() {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Model m;
  m.cameras =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: 3\n"
      "1 SIMPLE_PINHOLE 640 480 500 320 240\n"
      "2 PINHOLE 800 600 610.5 590.25 401 299\n"
      "3 OPENCV 1024 768 700 710 512.5 383.5 0.01 -0.002 0.0001 0.0002\n";
  const int camera_of_image[] = {2, 1, 3, 1};
  const std::int64_t image_ids[] = {5, 2, 9, 7};  // not in order on purpose
  const double K_params[4][4] = {{610.5, 590.25, 401, 299}, {500, 500, 320, 240},
                                 {700, 710, 512.5, 383.5}, {500, 500, 320, 240}};
  const int num_points = 12;
  std::vector<Vec3> X(num_points);
  for (Vec3& x : X) {
    for (int i = 0; i < 3; ++i) x(i) = unit(Rng());
  }
  std::vector<std::string> tracks(num_points);
  m.images =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: 1000000000, mean observations per image: 1e9\n";
  for (int i = 0; i < 4; ++i) {
    Eigen::Quaterniond q(1.0, 0.2 * unit(Rng()), 0.2 * unit(Rng()), 0.2 * unit(Rng()));
    q.normalize();
    const Vec3 t(0.3 * unit(Rng()), 0.3 * unit(Rng()), 5.0 + unit(Rng()));
    m.images += std::to_string(image_ids[i]) + " " + FormatDouble(q.w()) + " " +
                FormatDouble(q.x()) + " " + FormatDouble(q.y()) + " " + FormatDouble(q.z()) + " " +
                FormatDouble(t.x()) + " " + FormatDouble(t.y()) + " " + FormatDouble(t.z()) + " " +
                std::to_string(camera_of_image[i]) + " shot " + std::to_string(image_ids[i]) +
                ".png\n";
    if (i == 3) {  // an image that sees nothing: an empty POINTS2D line
      m.images += "\n";
      continue;
    }
    const double* k = K_params[i];
    int index = 0;
    for (int j = 0; j < num_points; ++j) {
      if ((i + j) % 4 == 0) continue;  // not seen here
      if (j % 5 == 0) {                // a 2D point of no 3D point
        m.images += "1.5 2.5 -1 ";
        ++index;
      }
      const Vec3 x = q.toRotationMatrix() * X[j] + t;
      m.images += FormatDouble(k[0] * x.x() / x.z() + k[2]) + " " +
                  FormatDouble(k[1] * x.y() / x.z() + k[3]) + " " + std::to_string(100 + j) + " ";
      tracks[j] += " " + std::to_string(image_ids[i]) + " " + std::to_string(index++);
      ++m.observations;
    }
    m.images += "\n";
  }
  m.points3d = "# 3D point list with one line of data per point:\n";
  for (int j = 0; j < num_points; ++j) {
    m.points3d += std::to_string(100 + j) + " " + FormatDouble(X[j].x()) + " " +
                  FormatDouble(X[j].y()) + " " + FormatDouble(X[j].z()) + " 255 128 0 0.5" +
                  tracks[j] + "\n";
  }
  m.image_ids = {2, 5, 7, 9};
  return m;
}

std::string WriteModel(const Model& m, const std::string& name) {
  const std::string dir = TempDir(name);
  EXPECT_TRUE(WriteStringToFile(dir + "/cameras.txt", m.cameras).ok());
  EXPECT_TRUE(WriteStringToFile(dir + "/images.txt", m.images).ok());
  EXPECT_TRUE(WriteStringToFile(dir + "/points3D.txt", m.points3d).ok());
  return dir;
}

TEST(ColmapFormat, ReadsAModelAndItsGroundTruthReprojects) {
  const Model model = MakeModel();
  const std::string dir = WriteModel(model, "model");
  Result<RawTracks> raw = ReadColmap(dir);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "colmap");
  EXPECT_EQ(raw->source, dir + "/images.txt");
  ASSERT_EQ(raw->frames.size(), 4u);
  for (int f = 0; f < 4; ++f) EXPECT_EQ(raw->frames[f].label, model.image_ids[f]);
  EXPECT_EQ(raw->frames[0].name, "shot 2.png");  // blanks inside a name are kept
  EXPECT_EQ(raw->frames[0].width, 640);
  EXPECT_EQ(raw->frames[1].width, 800);
  EXPECT_EQ(raw->frames[1].height, 600);
  EXPECT_EQ(raw->frames[3].width, 1024);
  EXPECT_EQ(static_cast<std::int64_t>(raw->observations.size()), model.observations);
  ASSERT_EQ(raw->ground_truth.cameras.size(), 4u);
  ASSERT_EQ(raw->ground_truth.points.cols(), 12);
  EXPECT_EQ(raw->ground_truth.point_labels[3], 103);

  double worst = 0.0;
  for (const RawObservation& o : raw->observations) {
    const auto& labels = raw->ground_truth.point_labels;
    const auto j = std::find(labels.begin(), labels.end(), o.track) - labels.begin();
    ASSERT_LT(j, 12);
    const Vec3 x = raw->ground_truth.cameras[o.frame] * raw->ground_truth.points.col(j).homogeneous();
    worst = std::max(worst, (x.hnormalized() - Vec2(o.x, o.y)).norm());
  }
  EXPECT_LT(worst, 1e-9);

  ValidationSummary summary;
  Result<Tracks> tracks = ValidateTracks(*raw, ValidationOptions(), &summary);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  EXPECT_EQ(tracks->track_label(0), 100);
  // The image that sees nothing stays a frame, flagged weak.
  EXPECT_EQ(tracks->num_frames(), 4);
  EXPECT_EQ(tracks->frame_size(2), 0);
}

TEST(ColmapFormat, ShiftsToPsfmPixelCentres) {
  const std::string cameras = "1 SIMPLE_RADIAL 100 80 50 50.5 40.5 0.1\n";
  const std::string images = "1 1 0 0 0 0 0 1 1 a.png\n60.5 40.5 7 0.5 0.5 -1\n";
  const std::string points = "7 0.2 0 0 0 0 0 0 1 0\n";
  Result<RawTracks> raw = ParseColmap(cameras, images, points, "m");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->observations.size(), 1u);
  EXPECT_EQ(raw->observations[0].x, 60.0);
  EXPECT_EQ(raw->observations[0].y, 40.0);
  EXPECT_EQ(raw->observations[0].line, 2);
  // Principal point (50.5, 40.5) in COLMAP's convention is (50, 40) in psfm's;
  // X = (0.2, 0, 0) at depth 1 projects to 50 + 50 * 0.2 = 60.
  const Mat34& P = raw->ground_truth.cameras[0];
  EXPECT_EQ(P(0, 2), 50.0);
  EXPECT_EQ(P(1, 2), 40.0);
  EXPECT_NEAR((P * Vec4(0.2, 0, 0, 1)).hnormalized().x(), 60.0, 1e-12);
}

TEST(ColmapFormat, ReadsThroughAnyOfItsFiles) {
  const std::string dir = WriteModel(MakeModel(), "files");
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    Result<RawTracks> raw = ReadColmap(dir + "/" + name);
    EXPECT_TRUE(raw.ok()) << name << ": " << raw.status().ToString();
  }
  ASSERT_TRUE(WriteStringToFile(dir + "/model.txt", "1 2 3\n").ok());
  Result<RawTracks> other = ReadColmap(dir + "/model.txt");
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.status().message().find("cameras.txt, images.txt and points3D.txt"),
            std::string::npos);
  EXPECT_EQ(ReadColmap(dir + "/absent").status().code(), Status::Code::kIoError);
  const std::string empty = TempDir("empty");
  EXPECT_EQ(ReadColmap(empty).status().code(), Status::Code::kIoError);
}

TEST(ColmapFormat, MalformedModelsNameFileAndLine) {
  const std::string cams = "1 PINHOLE 100 80 50 50 50 40\n";
  const std::string imgs = "3 1 0 0 0 0 0 1 1 a.png\n10 20 7 30 40 -1\n4 1 0 0 0 0 0 2 1 b.png\n11 21 7\n";
  const std::string pts = "7 0 0 1 0 0 0 0 3 0 4 0\n";
  ASSERT_TRUE(ParseColmap(cams, imgs, pts, "m").ok()) << ParseColmap(cams, imgs, pts, "m").status().ToString();
  auto parse = [](const std::string& c, const std::string& i, const std::string& p) {
    return ParseColmap(c, i, p, "m");
  };
  // cameras.txt
  EXPECT_TRUE(FailsAt(parse("1 PINHOLE 100 80 50 50 50\n", imgs, pts), "m/cameras.txt", 1,
                      "PINHOLE takes 4 parameters, found 3"));
  EXPECT_TRUE(FailsAt(parse("1 OPENCV_FISHEYE 100 80 1 2 3 4 5 6 7 8\n", imgs, pts),
                      "m/cameras.txt", 1, "not supported", Status::Code::kUnsupported));
  EXPECT_TRUE(FailsAt(parse("#\n1 PINHOLE -100 80 50 50 50 40\n", imgs, pts), "m/cameras.txt", 2,
                      "WIDTH and HEIGHT"));
  EXPECT_TRUE(FailsAt(parse(cams + cams, imgs, pts), "m/cameras.txt", 2, "appears twice"));
  EXPECT_TRUE(FailsAt(parse("1 PINHOLE 100 80 50 x 50 40\n", imgs, pts), "m/cameras.txt", 1, "'x'"));
  EXPECT_TRUE(FailsAt(parse("1 PINHOLE\n", imgs, pts), "m/cameras.txt", 1, "found 2 fields"));
  // images.txt
  EXPECT_TRUE(FailsAt(parse(cams, "", pts), "m/images.txt", 0, "no images"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 2 a.png\n\n", pts), "m/images.txt", 1,
                      "CAMERA_ID 2 is not in m/cameras.txt"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1 a.png\n", pts), "m/images.txt", 1,
                      "ends before its POINTS2D line"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1\n\n", pts), "m/images.txt", 1,
                      "found 9 fields"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 0 0 0 0 0 0 1 1 a.png\n\n", pts), "m/images.txt", 1,
                      "quaternion"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1 a.png\n10 20\n", pts), "m/images.txt", 2,
                      "triples"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1 a.png\n10 20 -7\n", pts), "m/images.txt", 2,
                      "POINT3D_ID -7"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1 a.png\n10 20 8\n", pts), "m/images.txt", 2,
                      "POINT3D_ID 8 is not in m/points3D.txt"));
  EXPECT_TRUE(FailsAt(parse(cams, "3 1 0 0 0 0 0 1 1 a.png\n10 y 7\n", pts), "m/images.txt", 2,
                      "'y'"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs + "3 1 0 0 0 0 0 1 1 c.png\n\n", pts), "m/images.txt", 5,
                      "IMAGE_ID 3 appears twice"));
  // points3D.txt: the TRACK lists must agree with the images.
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "7 0 0 1 0 0 0 0 3 0\n"), "m/points3D.txt", 1,
                      "lists 1 2D points, m/images.txt has 2"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "7 0 0 1 0 0 0 0 3 0 4 5\n"), "m/points3D.txt", 1,
                      "image 4 has no 2D point 5"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "7 0 0 1 0 0 0 0 3 1 4 0\n"), "m/points3D.txt", 1,
                      "refers to POINT3D_ID -1"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "7 0 0 1 0 0 0 0 3 0 6 0\n"), "m/points3D.txt", 1,
                      "IMAGE_ID 6 is not in"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, pts + pts), "m/points3D.txt", 2, "appears twice"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "7 0 0 1 0 0 0 0 3\n"), "m/points3D.txt", 1,
                      "found 9 fields"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, "-7 0 0 1 0 0 0 0\n"), "m/points3D.txt", 1, "negative"));
  EXPECT_TRUE(FailsAt(parse(cams, imgs, std::string("\xef\xbb\xbf\x01\x02\x03 7 8", 10)),
                      "m/points3D.txt", 1, "found 3 fields"));
}

}  // namespace
}  // namespace psfm::io
