#include "psfm/io/bal_format.h"

#include <cmath>

#include <Eigen/Geometry>

#include "psfm/core/validation.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::psfm::testing::Rng;
using ::psfm::testing::SharedDataPath;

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

constexpr char kTinyBal[] =
    "2 2 3\n0 0 10.5 -4.25\n1 0 -3 7\n1 1 0.5 0.25\n0.01\n-0.02\n0.03\n0.1\n0.2\n-5\n500\n1e-8\n"
    "0\n0 0 0\n0 0 -4\n400 0 0\n1 2 3\n-1 0.5 2\n";
// kTinyBal through `bzip2 -9`.
constexpr unsigned char kTinyBalBz2[] = {
    0x42, 0x5a, 0x68, 0x39, 0x31, 0x41, 0x59, 0x26, 0x53, 0x59, 0xc1, 0xfc, 0xe8, 0x84, 0x00,
    0x00, 0x2f, 0xd9, 0x00, 0x00, 0x10, 0x40, 0x03, 0x7e, 0xc0, 0x02, 0x00, 0x20, 0x00, 0x6a,
    0x1a, 0x64, 0x6a, 0x9e, 0x53, 0x68, 0x1a, 0x7a, 0x24, 0xd2, 0x19, 0x1d, 0xde, 0xe0, 0x9e,
    0x52, 0x73, 0xac, 0x3d, 0xa9, 0x04, 0x86, 0x40, 0x4a, 0x12, 0x55, 0x1f, 0x60, 0xfe, 0x0f,
    0x6c, 0x46, 0x18, 0xaa, 0x18, 0x93, 0x4c, 0x67, 0x0a, 0x7e, 0x0b, 0xdc, 0xed, 0x6c, 0xcd,
    0x6d, 0xa6, 0x4b, 0x90, 0x51, 0x0a, 0x5d, 0x5f, 0xc9, 0xea, 0xa5, 0xce, 0x78, 0x5d, 0xc9,
    0x14, 0xe1, 0x42, 0x43, 0x07, 0xf3, 0xa2, 0x10};

std::string TinyBz2() {
  return std::string(reinterpret_cast<const char*>(kTinyBalBz2), sizeof kTinyBalBz2);
}

// Mean distance between each observation and its point through its camera.
double MeanReprojectionError(const RawTracks& raw) {
  double sum = 0.0;
  for (const RawObservation& o : raw.observations) {
    const Vec3 x = raw.ground_truth.cameras[o.frame] *
                   raw.ground_truth.points.col(o.track).homogeneous();
    sum += (x.hnormalized() - Vec2(o.x, o.y)).norm();
  }
  return sum / static_cast<double>(raw.observations.size());
}

TEST(BalFormat, ReadsLadybugBzip2) {
  PSFM_REQUIRE_SHARED_DATA("bal_ladybug49/problem-49-7776-pre.txt.bz2");
  const std::string path = SharedDataPath("bal_ladybug49/problem-49-7776-pre.txt.bz2");
  Result<RawTracks> raw = ReadBal(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  EXPECT_EQ(raw->format, "bal");
  ASSERT_EQ(raw->frames.size(), 49u);
  EXPECT_EQ(raw->frames[48].label, 48);
  EXPECT_EQ(raw->observations.size(), 31843u);
  EXPECT_EQ(raw->observations.front().line, 2);
  EXPECT_EQ(raw->observations.back().line, 31844);
  EXPECT_EQ(raw->observations.back().track, 7775);
  ASSERT_EQ(raw->ground_truth.cameras.size(), 49u);
  ASSERT_EQ(raw->ground_truth.points.cols(), 7776);

  ValidationSummary summary;
  Result<Tracks> tracks = ValidateTracks(*raw, ValidationOptions(), &summary);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  EXPECT_EQ(summary.input_tracks, 7776);
  // Measured: every point is seen by at least two cameras, no duplicates, and
  // every camera sees at least 361 points: ValidateTracks drops nothing.
  EXPECT_EQ(summary.dropped_observations, 0) << summary.BriefReport();
  EXPECT_TRUE(summary.weak_frames.empty());
  EXPECT_EQ(tracks->num_frames(), 49);
  EXPECT_EQ(tracks->num_tracks(), 7776);
  EXPECT_EQ(tracks->num_observations(), 31843);

  // "-pre" holds BAL's starting estimates, not optimised ones: measured mean
  // residual 4.2086 px through the ground-truth cameras (BAL's own residual
  // of the distorted model is 4.2086 px too: the distortion is tiny here).
  EXPECT_NEAR(MeanReprojectionError(*raw), 4.2086, 1e-3);
  // Validation keeps each camera's lens.
  ASSERT_TRUE(tracks->frame_info(48).lens.has_value());
  EXPECT_EQ(tracks->frame_info(48).lens->k1, raw->frames[48].lens->k1);
}

TEST(BalFormat, CompressedAndPlainReadAlike) {
  Result<RawTracks> plain = ParseBal(kTinyBal, "tiny.txt");
  Result<RawTracks> packed = ParseBal(TinyBz2(), "tiny.txt.bz2");
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  ASSERT_TRUE(packed.ok()) << packed.status().ToString();
  ASSERT_EQ(plain->observations.size(), 3u);
  ASSERT_EQ(packed->observations.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(plain->observations[k].x, packed->observations[k].x);
    EXPECT_EQ(plain->observations[k].y, packed->observations[k].y);
    EXPECT_EQ(plain->observations[k].line, packed->observations[k].line);
  }
  // Camera 1 has no distortion: y flips, x stays.
  EXPECT_EQ(plain->observations[1].x, -3.0);
  EXPECT_EQ(plain->observations[1].y, -7.0);
  EXPECT_EQ(plain->observations[2].track, 1);
  EXPECT_EQ(plain->observations[2].frame, 1);
  // Two streams one after the other (pbzip2) read as their concatenation
  // would; a stream is a whole file here, so the concatenation has extra lines.
  EXPECT_TRUE(FailsAt(ParseBal(TinyBz2() + TinyBz2(), "two.bz2"), "two.bz2", 19, "unexpected"));
}

TEST(BalFormat, CorruptBzip2IsAClearError) {
  const std::string good = TinyBz2();
  EXPECT_TRUE(FailsAt(ParseBal(good.substr(0, 60), "cut.bz2"), "cut.bz2", 0, "truncated"));
  EXPECT_TRUE(FailsAt(ParseBal(good.substr(0, 3), "magic.bz2"), "magic.bz2", 0, "bzip2"));
  std::string flipped = good;
  flipped[40] = static_cast<char>(flipped[40] ^ 0x55);
  EXPECT_TRUE(FailsAt(ParseBal(flipped, "flip.bz2"), "flip.bz2", 0, "bzip2"));
  EXPECT_TRUE(FailsAt(ParseBal(good + "junk", "tail.bz2"), "tail.bz2", 0, "trailing garbage"));
  EXPECT_TRUE(FailsAt(ParseBal("BZh9 not really", "fake.bz2"), "fake.bz2", 0, "bzip2"));
}

TEST(BalFormat, ReadsTheParameterBlockAsAStream) {
  // The same problem with the parameters three a line.
  const std::string text =
      "2 2 3\n0 0 10.5 -4.25\n1 0 -3 7\n1 1 0.5 0.25\n0.01 -0.02 0.03\n0.1 0.2 -5\n500 1e-8 0\n"
      "0 0 0 0 0 -4 400 0 0\n1 2 3 -1 0.5 2\n";
  Result<RawTracks> a = ParseBal(kTinyBal, "a"), b = ParseBal(text, "b");
  ASSERT_TRUE(a.ok() && b.ok());
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a->observations[k].x, b->observations[k].x);
  EXPECT_EQ(a->ground_truth.cameras[1], b->ground_truth.cameras[1]);
  EXPECT_EQ(a->ground_truth.points, b->ground_truth.points);
}

// A BAL problem made from known cameras and points with strong distortion:
// the reader keeps the observations as the file has them (y down) with each
// camera's lens, which undistorts them onto the ideal points, where the
// reader's ground truth projects the points.
TEST(BalFormat, KeepsTheDistortedObservationsAndEachCamerasLens) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int num_cameras = 5, num_points = 40;
  std::string obs_text, param_text;
  struct Ideal {
    double u, v;
  };
  std::vector<Ideal> ideal;
  std::vector<double> focal;
  for (int c = 0; c < num_cameras; ++c) {
    const Vec3 r(0.3 * unit(Rng()), 0.3 * unit(Rng()), 0.3 * unit(Rng()));
    const Vec3 t(0.5 * unit(Rng()), 0.5 * unit(Rng()), -6.0 + unit(Rng()));
    const double f = 600 + 100 * unit(Rng()), k1 = 0.15 * unit(Rng()), k2 = 0.02 * unit(Rng());
    focal.push_back(f);
    for (double v : {r.x(), r.y(), r.z(), t.x(), t.y(), t.z(), f, k1, k2}) {
      param_text += FormatDouble(v) + "\n";
    }
    const Mat3 R = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
    std::mt19937_64 point_rng(7);  // the same points for every camera
    for (int j = 0; j < num_points; ++j) {
      Vec3 X;
      for (int i = 0; i < 3; ++i) X(i) = unit(point_rng);  // in the order they are written
      const Vec3 P = R * X + t;
      const Vec2 p = -P.head<2>() / P.z();
      const double r2 = p.squaredNorm();
      const Vec2 x = f * (1.0 + k1 * r2 + k2 * r2 * r2) * p;
      obs_text += std::to_string(c) + " " + std::to_string(j) + " " + FormatDouble(x.x()) + " " +
                  FormatDouble(x.y()) + "\n";
      ideal.push_back({f * p.x(), -f * p.y()});
    }
  }
  std::mt19937_64 point_rng(7);
  for (int j = 0; j < num_points; ++j) {
    for (int i = 0; i < 3; ++i) param_text += FormatDouble(unit(point_rng)) + "\n";
  }
  const std::string text = std::to_string(num_cameras) + " " + std::to_string(num_points) + " " +
                           std::to_string(num_cameras * num_points) + "\n" + obs_text + param_text;
  Result<RawTracks> raw = ParseBal(text, "synthetic.txt");
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_EQ(raw->observations.size(), ideal.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < ideal.size(); ++k) {
    const RawObservation& o = raw->observations[k];
    const double scale = focal[o.frame];
    // As the file has it (y down), and through its camera's lens back to the ideal point.
    const std::optional<RadialDistortion>& lens = raw->frames[o.frame].lens;
    ASSERT_TRUE(lens.has_value());
    EXPECT_EQ(lens->unit, scale);
    EXPECT_EQ(lens->centre, Vec2::Zero());
    Vec2 undistorted;
    ASSERT_TRUE(Undistort(*lens, Vec2(o.x, o.y), &undistorted));
    EXPECT_NEAR(undistorted.x(), ideal[k].u, 1e-9 * scale);
    EXPECT_NEAR(undistorted.y(), ideal[k].v, 1e-9 * scale);
    EXPECT_LT((Distort(*lens, undistorted) - Vec2(o.x, o.y)).norm(), 1e-9 * scale);
    const Vec3 x = raw->ground_truth.cameras[o.frame] *
                   raw->ground_truth.points.col(o.track).homogeneous();
    EXPECT_GT(x.z(), 0.0);  // in front of the camera, depth positive
    worst = std::max(worst, (x.hnormalized() - undistorted).norm() / scale);
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(BalFormat, MalformedFilesNameFileAndLine) {
  EXPECT_TRUE(FailsAt(ParseBal("", "b"), "b", 0, "empty"));
  EXPECT_TRUE(FailsAt(ParseBal("2 2\n", "b"), "b", 1, "header"));
  EXPECT_TRUE(FailsAt(ParseBal("-1 2 3\n", "b"), "b", 1, "header"));
  EXPECT_TRUE(FailsAt(ParseBal("1000000000 1000000000 1000000000\n0 0 1 2\n", "b"), "b", 1,
                      "more than"));
  EXPECT_TRUE(FailsAt(ParseBal("9223372036854775807 1 1\n", "b"), "b", 1, "more than"));
  EXPECT_TRUE(FailsAt(ParseBal(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "b"), "b", 1,
                      "header"));

  // Line by line from the tiny problem: one thing broken at a time.
  auto with_line = [](int line, const std::string& replacement) {
    std::string text = kTinyBal;
    std::size_t begin = 0;
    for (int l = 1; l < line; ++l) begin = text.find('\n', begin) + 1;
    const std::size_t end = text.find('\n', begin);
    return text.replace(begin, end - begin, replacement);
  };
  EXPECT_TRUE(FailsAt(ParseBal(with_line(3, "2 0 1 1"), "b"), "b", 3, "camera index 2 outside 0..1"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(3, "1 -1 1 1"), "b"), "b", 3, "point index -1"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(3, "1 5 1 1"), "b"), "b", 3, "point index 5"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(3, "1 0 1"), "b"), "b", 3, "found 3 fields"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(3, "a 0 1 1"), "b"), "b", 3, "'a'"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(4, "1 1 0.5 y"), "b"), "b", 4, "'y'"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(9, "0.2x"), "b"), "b", 9, "'0.2x'"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(11, "0"), "b"), "b", 11, "focal length 0"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(11, "inf"), "b"), "b", 11, "finite"));
  EXPECT_TRUE(FailsAt(ParseBal(with_line(18, "-1 0.5 2 7"), "b"), "b", 18, "unexpected '7'"));
  // Truncated, in the observations and in the parameters.
  // (The size check of the header is loose: a comment pads this short file
  // past it, as the bulk of a large truncated file would.)
  EXPECT_TRUE(FailsAt(ParseBal("2 2 3\n0 0 10.5 -4.25\n1 0 -3 7\n#" + std::string(100, '-'), "b"),
                      "b", 4, "ends after 2 of the 3 observations"));
  const std::string no_points = std::string(kTinyBal).substr(0, std::string(kTinyBal).find("1 2 3"));
  EXPECT_TRUE(FailsAt(ParseBal(no_points, "b"), "b", 16, "ends after 18 of the 24"));
  // A distortion with no inverse at the observed radius (k1 very negative).
  EXPECT_TRUE(FailsAt(ParseBal(with_line(12, "-5000"), "b"), "b", 2, "cannot undistort"));
}

}  // namespace
}  // namespace psfm::io
