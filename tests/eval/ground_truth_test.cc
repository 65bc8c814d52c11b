#include "psfm/eval/ground_truth.h"
#include "psfm/io/points_format.h"

#include <cmath>
#include <iostream>
#include <random>

#include <Eigen/Dense>

#include "psfm/core/validation.h"
#include "psfm/eval/point_error.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/projective_alignment.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Mat3 RandomRotation() {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()), g(testing::Rng()));
  return q.normalized().toRotationMatrix();
}

// A camera at `centre` looking at the origin, in pixels (f = 800, c = (320, 240)).
Mat34 LookAt(const Vec3& centre) {
  const Vec3 z = (-centre).normalized();
  Vec3 x = Vec3::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R << x.transpose(), y.transpose(), z.transpose();
  Mat3 K;
  K << 800, 0, 320, 0, 800, 240, 0, 0, 1;
  Mat34 Rt;
  Rt << R, -R * centre;
  return K * Rt;
}

struct Scene {
  Cameras cameras;
  std::vector<Vec3> centres;
  Points3 points;
};

// Cameras on an arc about 10 units from the origin, points in a unit ball.
Scene MakeScene(int num_cameras, int num_points) {
  std::uniform_real_distribution<double> u(-1, 1);
  Scene s;
  for (int i = 0; i < num_cameras; ++i) {
    const double a = 0.8 * i / std::max(1, num_cameras - 1) - 0.4;
    const Vec3 c(10 * std::sin(a), 0.5 * u(testing::Rng()), -10 * std::cos(a));
    s.centres.push_back(c);
    s.cameras.push_back(LookAt(c));
  }
  s.points.resize(3, num_points);
  for (int j = 0; j < num_points; ++j) {
    Vec3 X;
    do {
      X = Vec3(u(testing::Rng()), u(testing::Rng()), u(testing::Rng()));
    } while (X.norm() > 1.0);
    s.points.col(j) = X;
  }
  return s;
}

// sqrt(mean |x - centroid|²).
double Spread(const Points3& X) {
  const Vec3 mean = X.rowwise().mean();
  return std::sqrt((X.colwise() - mean).squaredNorm() / static_cast<double>(X.cols()));
}

// The truth moved by H0^-1: cameras T_i H0 (scaled arbitrarily), points H0^-1 X.
void MoveProjectively(const Scene& truth, const Mat4& H0, Cameras* cameras, Points4* points) {
  std::uniform_real_distribution<double> scale(0.01, 100.0);
  cameras->clear();
  for (const Mat34& T : truth.cameras) cameras->push_back(scale(testing::Rng()) * T * H0);
  *points = H0.inverse() * HomogeneousPoints(truth.points);
  for (Eigen::Index j = 0; j < points->cols(); ++j) points->col(j) *= -scale(testing::Rng());
}

TEST(GroundTruthAlignment, Names) {
  EXPECT_STREQ(ToString(GroundTruthAlignment::kProjective), "projective");
  EXPECT_STREQ(ToString(GroundTruthAlignment::kSimilarity), "similarity");
}

TEST(EvaluateProjective, RecoversAProjectivelyMovedTruthExactly) {
  const Scene truth = MakeScene(6, 40);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Cameras cameras;
  Points4 points;
  MoveProjectively(truth, H0, &cameras, &points);
  const Result<GroundTruthEvaluation> e =
      EvaluateProjective(cameras, points, truth.cameras, &truth.points);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->alignment, GroundTruthAlignment::kProjective);
  EXPECT_THAT(e->transform, testing::EqualsUpToScale(H0, 1e-9));
  EXPECT_NEAR(e->transform.norm(), 1.0, 1e-12);
  EXPECT_EQ(e->cameras_compared, 6);
  EXPECT_LT(e->camera_centre_error_rel, 1e-9);
  EXPECT_LT(e->camera_centre_error_rms, 1e-8);
  EXPECT_TRUE(e->has_points);
  EXPECT_EQ(e->points_compared, 40);
  EXPECT_EQ(e->points_missing, 0);
  EXPECT_LT(e->point_error_rel, 1e-9);
  EXPECT_LE(e->point_error_mean, e->point_error_max);
}

TEST(EvaluateProjective, ThreeCamerasSufficeAndPointsAreOptional) {
  const Scene truth = MakeScene(3, 20);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Cameras cameras;
  Points4 points;
  MoveProjectively(truth, H0, &cameras, &points);
  const Result<GroundTruthEvaluation> e = EvaluateProjective(cameras, points, truth.cameras);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_LT(e->camera_centre_error_rel, 1e-9);
  EXPECT_FALSE(e->has_points);
  EXPECT_TRUE(std::isnan(e->point_error_rel));
  EXPECT_EQ(e->points_compared, 0);
}

TEST(EvaluateProjective, MeasuresAMovedPointExactlyAndCountsMissingOnes) {
  // H is fitted to the cameras only, so a point moved by d in the truth's frame
  // is off by exactly |d|, and the others by nothing.
  const int n = 50;
  const Scene truth = MakeScene(5, n);
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Cameras cameras;
  Points4 points;
  MoveProjectively(truth, H0, &cameras, &points);
  const Vec3 d(0.3, -0.4, 1.2);  // |d| = 1.3
  points.col(7) = H0.inverse() * Homogeneous(Vec3(truth.points.col(7)) + d);
  points.col(11).setConstant(std::numeric_limits<double>::quiet_NaN());
  Points3 truth_points = truth.points;
  truth_points.col(12).setConstant(std::numeric_limits<double>::quiet_NaN());  // unknown truth
  const Result<GroundTruthEvaluation> e =
      EvaluateProjective(cameras, points, truth.cameras, &truth_points);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->points_compared, n - 2);
  EXPECT_EQ(e->points_missing, 1);
  EXPECT_NEAR(e->point_error_max, 1.3, 1e-9);
  EXPECT_NEAR(e->point_error_mean, 1.3 / (n - 2), 1e-9);
  // Relative to the spread of every finite true point (measured or not).
  Points3 finite(3, n - 1);
  for (int j = 0, k = 0; j < n; ++j)
    if (j != 12) finite.col(k++) = truth_points.col(j);
  EXPECT_NEAR(e->point_error_rel, 1.3 / (n - 2) / Spread(finite), 1e-9);
  EXPECT_LT(e->camera_centre_error_rel, 1e-9);
}

TEST(EvaluateProjective, CentreErrorsAreInTheTruthsUnits) {
  // Not exact: reconstructed cameras whose centres were moved by 0.05 units
  // (RMS) before the projective change of frame come out with an RMS centre
  // error of that order, in the truth's units. The fit minimizes an algebraic
  // error of the camera matrices, not the centre error: it attributes part of
  // the discrepancy to the frame and measures about 2.1 δ here (seed 1), while
  // the true change of frame would give δ. The bounds catch a wrong unit or
  // scale, not a factor of two.
  const int num_cameras = 8;
  Scene truth = MakeScene(num_cameras, 60);
  Scene moved = truth;
  std::normal_distribution<double> g;
  double sum = 0.0;
  for (int i = 0; i < num_cameras; ++i) {
    const Vec3 d = Vec3(g(testing::Rng()), g(testing::Rng()), g(testing::Rng())).normalized() * 0.05;
    sum += d.squaredNorm();
    // The same K and R, the centre moved.
    Mat34 M = truth.cameras[i];
    M.col(3) = -M.leftCols<3>() * (truth.centres[i] + d);
    moved.cameras[i] = M;
  }
  const double delta_rms = std::sqrt(sum / num_cameras);
  Points3 spread_of(3, num_cameras);
  for (int i = 0; i < num_cameras; ++i) spread_of.col(i) = truth.centres[i];
  const Mat4 H0 = testing::RandomProjectiveTransform();
  Cameras cameras;
  Points4 points;
  MoveProjectively(moved, H0, &cameras, &points);
  const Result<GroundTruthEvaluation> e =
      EvaluateProjective(cameras, points, truth.cameras, &truth.points);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  std::cout << "centres moved by " << delta_rms << " RMS: " << e->BriefReport() << "\n";
  EXPECT_GT(e->camera_centre_error_rms, 0.2 * delta_rms);
  EXPECT_LT(e->camera_centre_error_rms, 4.0 * delta_rms);
  EXPECT_NEAR(e->camera_centre_error_rel, e->camera_centre_error_rms / Spread(spread_of), 1e-12);
}

TEST(EvaluateProjective, RefusesBadInput) {
  const Scene truth = MakeScene(5, 20);
  Cameras cameras;
  Points4 points;
  MoveProjectively(truth, testing::RandomProjectiveTransform(), &cameras, &points);

  Cameras fewer(truth.cameras.begin(), truth.cameras.end() - 1);
  Result<GroundTruthEvaluation> e = EvaluateProjective(cameras, points, fewer, &truth.points);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), Status::Code::kInvalidInput);
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("4 cameras for the reconstruction's 5"));

  const Points3 short_points = truth.points.leftCols(19);
  e = EvaluateProjective(cameras, points, truth.cameras, &short_points);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("19 points for the reconstruction's 20"));

  Cameras two(cameras.begin(), cameras.begin() + 2), two_true(truth.cameras.begin(),
                                                               truth.cameras.begin() + 2);
  e = EvaluateProjective(two, points, two_true);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("at least 3 cameras"));

  Cameras nan_camera = cameras;
  nan_camera[2](1, 1) = std::numeric_limits<double>::quiet_NaN();
  e = EvaluateProjective(nan_camera, points, truth.cameras);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("camera 2"));

  Cameras nan_truth = truth.cameras;
  nan_truth[3](0, 0) = std::numeric_limits<double>::infinity();
  e = EvaluateProjective(cameras, points, nan_truth);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("camera 3 is not finite"));

  Cameras affine_truth = truth.cameras;
  affine_truth[1].row(2) << 0, 0, 0, 1;  // centre at infinity
  e = EvaluateProjective(cameras, points, affine_truth);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("centre at infinity"));

  // One camera repeated on both sides: T H ~ M leaves H free up to c v^T (c
  // the true centre), the alignment is not determined.
  const Cameras same(5, cameras[0]), same_truth(5, truth.cameras[0]);
  e = EvaluateProjective(same, points, same_truth);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), Status::Code::kFailed);
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("degenerate"));
  // Repeated on one side only, it is determined, and far off: measured, not refused.
  e = EvaluateProjective(same, points, truth.cameras);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_GT(e->camera_centre_error_rel, 0.3);
}

// The reconstruction = the truth under s R x + t.
struct MovedMetric {
  std::vector<Vec3> centres;
  Points3 points;
};
MovedMetric MoveBySimilarity(const Scene& truth, double s, const Mat3& R, const Vec3& t) {
  MovedMetric m;
  for (const Vec3& c : truth.centres) m.centres.push_back(s * R * c + t);
  m.points = ((s * R) * truth.points).colwise() + t;
  return m;
}

TEST(EvaluateSimilarity, RecoversAMovedTruthExactly) {
  const Scene truth = MakeScene(6, 30);
  const Mat3 R = RandomRotation();
  const MovedMetric m = MoveBySimilarity(truth, 0.25, R, Vec3(3, -7, 11));
  const Result<GroundTruthEvaluation> e =
      EvaluateSimilarity(m.centres, m.points, truth.cameras, &truth.points);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->alignment, GroundTruthAlignment::kSimilarity);
  EXPECT_NEAR(e->scale, 4.0, 1e-9);
  const Mat3 sR = e->transform.topLeftCorner<3, 3>();
  EXPECT_TRUE(sR.isApprox(4.0 * R.transpose(), 1e-9));
  EXPECT_EQ(e->transform.row(3), Eigen::RowVector4d(0, 0, 0, 1));
  EXPECT_LT(e->camera_centre_error_rel, 1e-10);
  EXPECT_LT(e->point_error_rel, 1e-10);
  EXPECT_EQ(e->points_compared, 30);
}

TEST(EvaluateSimilarity, GivesTheExactErrorOfAPerturbationNoSimilarityAbsorbs) {
  // True centres on a unit square's corners (±1, ±1, 0); reconstructed ones
  // lifted by +δ, -δ, +δ, -δ out of the plane. No rotation, translation or
  // scale change reduces that pattern, but the fitted scale is 2 / (2 + δ²):
  // the error per centre is |(s - 1) c_xy| ⊕ s δ, the same for all four.
  const double delta = 0.1;
  const Vec3 corners[4] = {{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  Scene truth;
  std::vector<Vec3> lifted;
  for (int i = 0; i < 4; ++i) {
    truth.centres.push_back(corners[i] + Vec3(0, 0, -10));
    truth.cameras.push_back(LookAt(truth.centres.back()));
    lifted.push_back(truth.centres.back() + Vec3(0, 0, i % 2 == 0 ? delta : -delta));
  }
  truth.points = Points3::Zero(3, 1);
  // Seen through an arbitrary similarity, which the fit undoes.
  const Mat3 R = RandomRotation();
  std::vector<Vec3> centres;
  for (const Vec3& c : lifted) centres.push_back(7.0 * R * c + Vec3(1, 2, 3));
  const Result<GroundTruthEvaluation> e =
      EvaluateSimilarity(centres, Points3::Zero(3, 1), truth.cameras);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  const double s = 2.0 / (2.0 + delta * delta);
  const double expected_rms = std::sqrt(2.0 * (s - 1) * (s - 1) + s * s * delta * delta);
  EXPECT_NEAR(e->scale, s / 7.0, 1e-12);
  EXPECT_NEAR(e->camera_centre_error_rms, expected_rms, 1e-12);
  EXPECT_NEAR(e->camera_centre_error_rel, expected_rms / std::sqrt(2.0), 1e-12);
}

TEST(EvaluateSimilarity, MeasuresAMovedPoint) {
  const Scene truth = MakeScene(4, 10);
  MovedMetric m = MoveBySimilarity(truth, 2.0, RandomRotation(), Vec3(1, 1, 1));
  // Point 3 moved by 1.0 in reconstruction units is 0.5 truth units (scale 2).
  // The centres' fit does not see it; the points' own similarity (the least
  // squares fit) absorbs part of it, so its error lies below what the exact
  // similarity leaves on point 3 (0.5), their squares sum to less than the
  // exact similarity's 0.25, and the largest is point 3's.
  m.points.col(3) += Vec3(0, 1.0, 0);
  m.points.col(5).setConstant(std::numeric_limits<double>::quiet_NaN());
  const Result<GroundTruthEvaluation> e =
      EvaluateSimilarity(m.centres, m.points, truth.cameras, &truth.points);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->points_compared, 9);
  EXPECT_EQ(e->points_missing, 1);
  EXPECT_NEAR(e->camera_centre_error_rms, 0.0, 1e-12);
  EXPECT_GT(e->point_error_max, 0.25);
  EXPECT_LT(e->point_error_max, 0.5);
  double sum_squares = 0.0, largest_elsewhere = 0.0;
  const Mat4& T = e->point_transform;
  for (int j = 0; j < truth.points.cols(); ++j) {
    if (j == 5) continue;
    const Vec3 aligned = T.topLeftCorner<3, 3>() * m.points.col(j) + T.topRightCorner<3, 1>();
    const double error = (aligned - truth.points.col(j)).norm();
    sum_squares += error * error;
    if (j != 3) largest_elsewhere = std::max(largest_elsewhere, error);
  }
  EXPECT_LT(sum_squares, 0.25);
  EXPECT_LT(largest_elsewhere, e->point_error_max);
  EXPECT_NEAR(e->point_error_rel, e->point_error_mean / Spread(truth.points), 1e-12);
}

// Every point seen by every camera of the scene.
Tracks ProjectAll(const Scene& scene) {
  std::vector<Observation> observations;
  for (int i = 0; i < static_cast<int>(scene.cameras.size()); ++i) {
    for (int j = 0; j < scene.points.cols(); ++j) {
      const Vec3 x = scene.cameras[i] * Homogeneous(Vec3(scene.points.col(j)));
      observations.push_back({x(0) / x(2), x(1) / x(2), i, j});
    }
  }
  return Tracks(static_cast<int>(scene.cameras.size()), static_cast<int>(scene.points.cols()),
                observations);
}

// The scene in a left-handed frame: X' = D X, P' = P diag(D, 1), so that
// P' X' = P X and the images are the same.
Scene Mirrored(const Scene& scene) {
  const Eigen::Vector3d d(1, 1, -1);
  Scene m = scene;
  for (Mat34& P : m.cameras) P.leftCols<3>() = P.leftCols<3>() * d.asDiagonal();
  for (Vec3& c : m.centres) c = d.asDiagonal() * c;
  m.points = d.asDiagonal() * scene.points;
  return m;
}

// A truth without points still has a handedness: the tracks, triangulated
// with the true cameras, show it.
TEST(EvaluateSimilarity, ReadsAMirroredTruthFromTheTracksWithoutPoints) {
  const Scene truth = MakeScene(6, 40);
  const Tracks tracks = ProjectAll(truth);
  const Scene mirrored = Mirrored(truth);
  EXPECT_FALSE(TruthFrameIsMirrored(truth.cameras, tracks));
  EXPECT_TRUE(TruthFrameIsMirrored(mirrored.cameras, tracks));
  EXPECT_TRUE(TruthFrameIsMirrored(mirrored.cameras, mirrored.points));

  // The right-handed reconstruction (the truth itself, moved) against the
  // mirrored truth: exact with the tracks; a rotation cannot reach it.
  const MovedMetric m = MoveBySimilarity(truth, 0.5, RandomRotation(), Vec3(1, 2, 3));
  const Result<GroundTruthEvaluation> with_tracks =
      EvaluateSimilarity(m.centres, m.points, mirrored.cameras, nullptr, &tracks);
  ASSERT_TRUE(with_tracks.ok()) << with_tracks.status().ToString();
  EXPECT_TRUE(with_tracks->truth_mirrored);
  EXPECT_LT(with_tracks->camera_centre_error_rel, 1e-10);
  const Result<GroundTruthEvaluation> without =
      EvaluateSimilarity(m.centres, m.points, mirrored.cameras);
  ASSERT_TRUE(without.ok()) << without.status().ToString();
  EXPECT_FALSE(without->truth_mirrored);
  EXPECT_GT(without->camera_centre_error_rel, 0.01);
}

TEST(EvaluateSimilarity, RefusesBadInput) {
  const Scene truth = MakeScene(4, 10);
  const MovedMetric m = MoveBySimilarity(truth, 1.0, Mat3::Identity(), Vec3::Zero());
  std::vector<Vec3> three(m.centres.begin(), m.centres.end() - 1);
  Result<GroundTruthEvaluation> e = EvaluateSimilarity(three, m.points, truth.cameras);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), Status::Code::kInvalidInput);

  const Points3 more_truth = Points3::Zero(3, 11);
  e = EvaluateSimilarity(m.centres, m.points, truth.cameras, &more_truth);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("11 points for the reconstruction's 10"));

  std::vector<Vec3> nan_centres = m.centres;
  nan_centres[1](2) = std::numeric_limits<double>::quiet_NaN();
  e = EvaluateSimilarity(nan_centres, m.points, truth.cameras);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("camera 1"));

  // Collinear centres (either side) leave the rotation about their line free.
  std::vector<Vec3> collinear;
  for (int i = 0; i < 4; ++i) collinear.push_back(Vec3(i, 2.0 * i, 0));
  e = EvaluateSimilarity(collinear, m.points, truth.cameras);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), Status::Code::kFailed);
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("collinear"));
  Cameras collinear_truth;
  for (int i = 0; i < 4; ++i) collinear_truth.push_back(LookAt(Vec3(i - 1.5, 0, -10)));
  e = EvaluateSimilarity(m.centres, m.points, collinear_truth);
  ASSERT_FALSE(e.ok());
  EXPECT_THAT(e.status().message(), ::testing::HasSubstr("collinear"));
}

TEST(GroundTruthPoints, ParsesAndNamesTheLineOfAProblem) {
  Result<Points3> p = io::ParseGroundTruthPoints("# header\n1 2 3\n\n-4e-1 5 6\n", "p.p3d");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->cols(), 2);
  EXPECT_EQ(p->col(1), Vec3(-0.4, 5, 6));

  p = io::ParseGroundTruthPoints("1 2 3\n1 2\n", "p.p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().message(), "p.p3d:2: expected a point 'X Y Z' (3 numbers), found 2 fields");
  p = io::ParseGroundTruthPoints("1 2 3\n1 2 3\n1 nan 3\n", "p.p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(p.status().message(), ::testing::StartsWith("p.p3d:3: non-finite"));
  p = io::ParseGroundTruthPoints("1 2 x\n", "p.p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(p.status().message(), ::testing::StartsWith("p.p3d:1: not a number"));
  p = io::ParseGroundTruthPoints("# nothing\n", "p.p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().message(), "p.p3d: no points");
  p = io::ReadGroundTruthPoints("/nonexistent/p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), Status::Code::kIoError);
}

TEST(GroundTruthPoints, FollowTheTrackLabels) {
  // Tracks labelled 4, 1, 2 (e.g. track 0 and 3 of the input dropped and the
  // rest renumbered): the points follow the labels.
  std::vector<Observation> obs;
  for (FrameIndex f = 0; f < 2; ++f)
    for (TrackIndex t = 0; t < 3; ++t) obs.push_back({1.0 * t, 2.0 * f, f, t});
  Tracks tracks(2, 3, obs);
  tracks.set_track_labels({4, 1, 2});
  Points3 by_label(3, 5);
  for (int j = 0; j < 5; ++j) by_label.col(j) = Vec3(j, 10 * j, 100 * j);
  Result<Points3> p = GroundTruthPointsForTracks(by_label, tracks, 5, "p3d");
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->col(0), Vec3(4, 40, 400));
  EXPECT_EQ(p->col(1), Vec3(1, 10, 100));
  EXPECT_EQ(p->col(2), Vec3(2, 20, 200));

  p = GroundTruthPointsForTracks(by_label, tracks, 6, "p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), Status::Code::kInvalidInput);
  EXPECT_THAT(p.status().message(), ::testing::StartsWith("p3d: has 5 points for the 6 tracks"));
  tracks.set_track_labels({4, 1, 7});
  p = GroundTruthPointsForTracks(by_label, tracks, 5, "p3d");
  ASSERT_FALSE(p.ok());
  EXPECT_THAT(p.status().message(), ::testing::HasSubstr("track 2 (label 7)"));
}

// ---- The shared real sets: psfm's default pipeline against Oxford's truth.

struct RealSet {
  const char* name;
  const char* tracks;
  const char* cameras;
  const char* points;  // nullptr = none
  // Bounds: about twice the measurements of docs/ground_truth.md. The
  // dinosaur's is a regression bound, not a claim of accuracy: a small object
  // seen from far away (near-affine views), whose projective reconstruction at
  // the best known optimum puts the camera centres far from the truth's
  // (measured 4.60 relative, median camera 0.6; the same with the alignment
  // fitted to the points).
  double max_centre_rel;
  double max_point_rel;
};

class RealGroundTruth : public ::testing::TestWithParam<RealSet> {};

TEST_P(RealGroundTruth, DefaultPipelineIsCloseToTheTruthAfterProjectiveAlignment) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.tracks);
  PSFM_REQUIRE_SHARED_DATA(set.cameras);
  if (set.points) PSFM_REQUIRE_SHARED_DATA(set.points);
  Result<RawTracks> raw = io::ReadRawTracks(testing::SharedDataPath(set.tracks));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ValidationSummary validation;
  Result<Tracks> tracks = ValidateTracks(*raw, {}, &validation);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Result<Cameras> truth_cameras = io::ReadCameras(testing::SharedDataPath(set.cameras));
  ASSERT_TRUE(truth_cameras.ok()) << truth_cameras.status().ToString();
  Points3 truth_points;
  if (set.points) {
    const std::string path = testing::SharedDataPath(set.points);
    Result<Points3> by_label = io::ReadGroundTruthPoints(path);
    ASSERT_TRUE(by_label.ok()) << by_label.status().ToString();
    Result<Points3> p =
        GroundTruthPointsForTracks(*by_label, *tracks, validation.input_tracks, path);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    truth_points = *p;
  }

  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct(ReconstructionOptions{}, *tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  const Result<GroundTruthEvaluation> e = EvaluateProjective(
      result.cameras, result.points, *truth_cameras, set.points ? &truth_points : nullptr);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  std::cout << set.name << ": " << tracks->num_frames() << " frames, " << tracks->num_tracks()
            << " tracks, normalized cost " << summary.final_stats.normalized_cost_px << " px\n  "
            << e->BriefReport() << "\n";
  if (set.points) {
    // For comparison, not asserted on: the points' error after the alignment
    // fitted to the points themselves (the least it can be).
    const Result<PointErrorStats> best =
        PointErrorAfterProjectiveAlignment(result.points, truth_points);
    ASSERT_TRUE(best.ok()) << best.status().ToString();
    std::cout << "  points fitted to themselves: mean " << best->mean << "\n";
  }
  EXPECT_EQ(e->cameras_compared, tracks->num_frames());
  EXPECT_LT(e->camera_centre_error_rel, set.max_centre_rel);
  if (set.points) {
    EXPECT_EQ(e->points_compared + e->points_missing, tracks->num_tracks());
    EXPECT_LT(e->point_error_rel, set.max_point_rel);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sets, RealGroundTruth,
    ::testing::Values(
        RealSet{"house", "oxford_house/house.measurements.txt", "oxford_house/house_cameras.txt",
                "oxford_house/raw/3D/house.p3d", 0.006, 0.0026},  // measured 0.00290, 0.00127
        RealSet{"merton1", "oxford_merton1/merton_1.measurements.txt",
                "oxford_merton1/merton1_cameras.txt", "oxford_merton1/raw/3D/p3d", 0.0015,
                0.0004},  // measured 0.000711, 0.000160
        RealSet{"dinosaur_trimmed", "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt",
                "oxford_dinosaur_trimmed/dino_cameras.txt", nullptr, 10.0, 0.0}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace psfm
