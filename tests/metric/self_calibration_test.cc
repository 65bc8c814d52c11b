// The metric upgrade: synthetic scenes whose cameras satisfy the priors (from
// psfm's own projective pipeline output), frame invariance, critical motion,
// bad input, and the Oxford sets against their ground truth (skipped when
// ../shared/data is absent).
//
// Errors are eval/ground_truth.h's similarity errors:
//   centre error  = RMS of the aligned centres' errors / RMS distance of the
//                   true centres from their centroid (aligned on the centres);
//   point error   = mean of the aligned points' errors / RMS distance of the
//                   true points from their centroid (aligned on the points).
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <Eigen/SVD>

#include "psfm/eval/ground_truth.h"
#include "psfm/geometry/camera.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/oxford_format.h"
#include "psfm/metric/self_calibration.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

std::vector<Vec3> Centres(const MetricReconstruction& r) {
  std::vector<Vec3> c;
  for (const MetricCamera& camera : r.cameras) c.push_back(camera.Centre());
  return c;
}

Cameras CamerasOf(const MetricReconstruction& r) {
  Cameras cameras;
  for (const MetricCamera& camera : r.cameras) cameras.push_back(camera.P());
  return cameras;
}

// Centre and point errors relative to the truth's size (eval/ground_truth.h:
// the centres aligned on the centres, the points on the points, a left-handed
// truth by a reflection); point -1 without true points.
struct Errors {
  double centre = -1, point = -1;
};
Errors ErrorsAgainst(const MetricReconstruction& metric, const Cameras& truth_cameras,
                     const Points3* truth_points) {
  const Result<GroundTruthEvaluation> e =
      EvaluateSimilarity(Centres(metric), metric.points, truth_cameras, truth_points);
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  if (!e.ok()) return {};
  return {e->camera_centre_error_rel, truth_points ? e->point_error_rel : -1};
}

bool HasWarning(const MetricUpgradeSummary& s, const std::string& code) {
  for (const Warning& w : s.warnings) {
    if (w.code == code) return true;
  }
  return false;
}

Reconstruction Projective(const Tracks& tracks) {
  Reconstruction r;
  const ReconstructionSummary summary = Reconstruct({}, tracks, &r);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  return r;
}

// A gaussian 4x4 transform of condition below 100: far worse conditioned
// frames than testing::RandomProjectiveTransform's, which the upgrade must
// not notice either.
Mat4 RandomGaussianTransform() {
  std::normal_distribution<double> g;
  while (true) {
    Mat4 G;
    for (int k = 0; k < 16; ++k) G(k) = g(testing::Rng());
    Eigen::JacobiSVD<Mat4> svd(G);
    if (svd.singularValues()(0) < 100 * svd.singularValues()(3)) return G;
  }
}

Reconstruction Transformed(const Reconstruction& r, const Mat4& G) {
  Reconstruction out = r;
  for (Mat34& M : out.cameras) M = M * G;
  out.points = G.inverse() * r.points;
  return out;
}

void Print(const std::string& name, const MetricUpgradeSummary& s, double centre, double point) {
  std::cout << name << ": centre error " << 100 * centre << " %, point error " << 100 * point
            << " %, time " << s.time_s << " s\n  " << s.BriefReport() << "\n  "
            << s.focal_length_choice << "; linear null ratio " << s.linear_null_ratio << "\n";
}

SelfCalibrationSceneOptions GeneralScene() {
  SelfCalibrationSceneOptions o;
  o.noise_px = 1.0;
  return o;
}

TEST(SelfCalibrationScene, CamerasSatisfyThePriors) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  ASSERT_EQ(scene.cameras.size(), 10u);
  EXPECT_EQ(scene.tracks.frame_info(0).width, 800);
  EXPECT_EQ(scene.tracks.frame_info(0).height, 600);
  for (const Mat3& K : scene.intrinsics) {
    EXPECT_EQ(K(0, 1), 0.0);
    EXPECT_EQ(K(0, 0), K(1, 1));
    EXPECT_DOUBLE_EQ(K(0, 2), 399.5);
    EXPECT_DOUBLE_EQ(K(1, 2), 299.5);
  }
  // Every point in front of every camera and inside the image.
  for (const Observation& o : scene.tracks.observations()) {
    EXPECT_GT(ProjectiveDepth(scene.cameras[o.frame], Homogeneous(Vec3(scene.points.col(o.track)))), 0);
    EXPECT_GT(o.x, -5);
    EXPECT_LT(o.x, 805);
    EXPECT_GT(o.y, -5);
    EXPECT_LT(o.y, 605);
  }
}

TEST(UpgradeToMetric, SyntheticSharedFocalLengthWithinTwoPercent) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  const Reconstruction projective = Projective(scene.tracks);
  MetricReconstruction metric;
  const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, projective.cameras,
                                                 projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  const Errors errors = ErrorsAgainst(metric, scene.cameras, &scene.points);
  const double centre = errors.centre, point = errors.point;
  Print("synthetic (shared f, 1 px)", s, centre, point);
  EXPECT_LE(centre, 0.02);
  EXPECT_TRUE(s.shared_focal_length);
  EXPECT_NEAR(s.focal_length_px[0], 900, 900 * 0.02);
  EXPECT_FALSE(HasWarning(s, "near_critical_motion"));
  EXPECT_FALSE(HasWarning(s, "priors_violated"));
  EXPECT_FALSE(HasWarning(s, "cheirality"));
  EXPECT_LT(s.max_skew, 0.01);
  EXPECT_LT(s.max_aspect_deviation, 0.01);
  // The metric BA cannot fit better than the projective optimum it starts
  // from; with true-to-prior cameras it should lose almost nothing.
  EXPECT_GE(s.final_normalized_cost_px, s.initial_normalized_cost_px * 0.999);
  EXPECT_LE(s.final_normalized_cost_px, s.initial_normalized_cost_px * 1.05);
  // Every R a rotation.
  for (size_t i = 0; i < metric.cameras.size(); ++i) {
    EXPECT_GT(metric.cameras[i].R.determinant(), 0.999);
    EXPECT_NEAR((metric.cameras[i].R * metric.cameras[i].R.transpose() - Mat3::Identity()).norm(), 0, 1e-9);
  }
}

TEST(UpgradeToMetric, HIsTheUpgradeOfTheInput) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  const Reconstruction projective = Projective(scene.tracks);
  MetricUpgradeOptions options;
  options.max_iterations = 0;  // no bundle adjustment: the cameras are P H exactly
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, scene.tracks, projective.cameras, projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  for (size_t i = 0; i < metric.cameras.size(); ++i) {
    EXPECT_THAT(metric.cameras[i].P(), testing::EqualsUpToScale(projective.cameras[i] * metric.H, 1e-8));
  }
  const Points4 X = metric.H.inverse() * projective.points;
  for (int j = 0; j < X.cols(); ++j) {
    EXPECT_LT((Dehomogenize(Vec4(X.col(j))) - metric.points.col(j)).norm(), 1e-8);
  }
}

TEST(UpgradeToMetric, SyntheticVaryingFocalLengthChoosesPerFrame) {
  SelfCalibrationSceneOptions o = GeneralScene();
  o.focal_variation = 0.2;
  const SyntheticScene scene = MakeSelfCalibrationScene(o, 5);
  const Reconstruction projective = Projective(scene.tracks);
  MetricReconstruction metric;
  const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, projective.cameras,
                                                 projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  const Errors errors = ErrorsAgainst(metric, scene.cameras, &scene.points);
  const double centre = errors.centre, point = errors.point;
  Print("synthetic (per-frame f ±20 %, 1 px)", s, centre, point);
  EXPECT_FALSE(s.shared_focal_length);
  EXPECT_LE(centre, 0.02);
  // Focal lengths up to the scale the centres' alignment leaves: compare ratios.
  for (size_t i = 0; i < metric.cameras.size(); ++i) {
    EXPECT_NEAR(s.focal_length_px[i] / scene.intrinsics[i](0, 0), 1.0, 0.03) << "frame " << i;
  }
}

// Two physical cameras (input camera ids 1 and 2): the second's images are
// the first's zoomed by 1.3 about the centre. kAuto weighs two focal lengths,
// one per camera, against one per frame, and keeps two.
TEST(UpgradeToMetric, FramesOfOneInputCameraShareAFocalLength) {
  const SelfCalibrationSceneOptions o = GeneralScene();
  const SyntheticScene scene = MakeSelfCalibrationScene(o, 3);
  const double zoom = 1.3;
  const Vec2 c((o.image_width - 1) / 2.0, (o.image_height - 1) / 2.0);
  std::vector<Observation> observations(scene.tracks.observations().begin(),
                                        scene.tracks.observations().end());
  for (Observation& x : observations) {
    if (x.frame % 2 == 1) {
      x.x = c.x() + zoom * (x.x - c.x());
      x.y = c.y() + zoom * (x.y - c.y());
    }
  }
  Tracks tracks(scene.tracks.num_frames(), scene.tracks.num_tracks(), observations);
  std::vector<FrameInfo> frames = scene.tracks.frame_infos();
  for (std::size_t f = 0; f < frames.size(); ++f) frames[f].camera_id = 1 + static_cast<int>(f % 2);
  tracks.set_frame_infos(frames);
  const Reconstruction projective = Projective(tracks);
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric({}, tracks, projective.cameras, projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  std::cout << s.focal_length_choice << "\n";
  EXPECT_EQ(s.focal_lengths, 2) << s.focal_length_choice;
  EXPECT_NE(s.focal_length_choice.find("per camera (2 cameras in the input)"), std::string::npos);
  for (std::size_t i = 0; i < metric.cameras.size(); ++i) {
    const double truth = scene.intrinsics[i](0, 0) * (i % 2 == 1 ? zoom : 1.0);
    EXPECT_NEAR(s.focal_length_px[i] / truth, 1.0, 0.03) << "frame " << i;
    EXPECT_EQ(s.focal_length_px[i], s.focal_length_px[i % 2]) << "frame " << i;
  }
  // Asked for per camera without camera ids: one focal length a frame.
  MetricUpgradeOptions per_camera;
  per_camera.focal_length = FocalLengthModel::kPerCamera;
  const MetricUpgradeSummary own = UpgradeToMetric(per_camera, scene.tracks, Projective(scene.tracks).cameras,
                                                   Projective(scene.tracks).points, &metric);
  ASSERT_TRUE(own.success) << own.message;
  EXPECT_EQ(own.focal_lengths, scene.tracks.num_frames());
}

TEST(UpgradeToMetric, InvariantToTheProjectiveFrame) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  const Reconstruction projective = Projective(scene.tracks);
  MetricReconstruction reference;
  const MetricUpgradeSummary s0 =
      UpgradeToMetric({}, scene.tracks, projective.cameras, projective.points, &reference);
  ASSERT_TRUE(s0.success) << s0.message;
  for (int trial = 0; trial < 5; ++trial) {
    const Reconstruction moved = Transformed(projective, RandomGaussianTransform());
    MetricReconstruction metric;
    const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, moved.cameras, moved.points, &metric);
    ASSERT_TRUE(s.success) << s.message;
    const Errors change = ErrorsAgainst(metric, CamerasOf(reference), &reference.points);
    const double centres = change.centre, points = change.point;
    std::cout << "trial " << trial << ": centres change " << 100 * centres << " %, points "
              << 100 * points << " %, focal " << s.focal_length_px[0] << " vs "
              << s0.focal_length_px[0] << "\n";
    EXPECT_LT(centres, 0.005);
    EXPECT_LT(points, 0.005);
    EXPECT_NEAR(s.focal_length_px[0] / s0.focal_length_px[0], 1.0, 0.005);
    EXPECT_EQ(s.shared_focal_length, s0.shared_focal_length);
  }
}

TEST(UpgradeToMetric, TurntableIsFlaggedNearCritical) {
  SelfCalibrationSceneOptions o = GeneralScene();
  o.motion = SelfCalibrationSceneOptions::Motion::kTurntable;
  o.num_frames = 12;
  const SyntheticScene scene = MakeSelfCalibrationScene(o, 7);
  const Reconstruction projective = Projective(scene.tracks);
  MetricReconstruction metric;
  const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, projective.cameras,
                                                 projective.points, &metric);
  const Errors errors = s.success ? ErrorsAgainst(metric, scene.cameras, &scene.points) : Errors();
  const double centre = errors.centre, point = errors.point;
  Print("synthetic turntable", s, centre, point);
  EXPECT_TRUE(HasWarning(s, "near_critical_motion")) << s.BriefReport();
  EXPECT_LT(s.critical_motion_score, 0.1);
}

// Gross errors (4 % of the observations moved by 25 px) barely move a robust
// projective fit, but in least squares they pull the metric bundle adjustment
// along directions the data hardly constrain; the default Huber loss, scaled
// from the projective fit's noise, keeps the frame of the clean data.
TEST(UpgradeToMetric, TheDefaultLossKeepsGrossErrorsFromPullingTheFrame) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  std::vector<Observation> observations(scene.tracks.observations().begin(),
                                        scene.tracks.observations().end());
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (std::size_t k = 0; k < observations.size(); k += 25) {
    const double a = angle(testing::Rng());
    observations[k].x += 25 * std::cos(a);
    observations[k].y += 25 * std::sin(a);
  }
  Tracks corrupted(scene.tracks.num_frames(), scene.tracks.num_tracks(), observations);
  std::vector<FrameInfo> frames;
  for (int i = 0; i < corrupted.num_frames(); ++i) frames.push_back(scene.tracks.frame_info(i));
  corrupted.set_frame_infos(frames);
  ReconstructionOptions robust;
  robust.bundle_adjustment.loss = RobustLoss::kHuber;
  robust.bundle_adjustment.loss_scale_px = 2.0;
  Reconstruction projective;
  ASSERT_TRUE(Reconstruct(robust, corrupted, &projective).IsSolutionUsable());

  auto upgrade = [&](const MetricUpgradeOptions& options, MetricUpgradeSummary* s) {
    MetricReconstruction metric;
    *s = UpgradeToMetric(options, corrupted, projective.cameras, projective.points, &metric);
    EXPECT_TRUE(s->success) << s->message;
    return s->success ? ErrorsAgainst(metric, scene.cameras, &scene.points) : Errors();
  };
  MetricUpgradeSummary robust_summary, plain_summary;
  const Errors with_loss = upgrade({}, &robust_summary);
  MetricUpgradeOptions least_squares;
  least_squares.loss = RobustLoss::kNone;
  const Errors without = upgrade(least_squares, &plain_summary);
  Print("gross errors, huber", robust_summary, with_loss.centre, with_loss.point);
  Print("gross errors, least squares", plain_summary, without.centre, without.point);
  EXPECT_EQ(robust_summary.loss, RobustLoss::kHuber);
  // 3 σ̂ of 1 px noise.
  EXPECT_NEAR(robust_summary.loss_scale_px, 3.0, 0.3);
  EXPECT_EQ(plain_summary.loss_scale_px, 0.0);
  // Measured 0.36 % / 0.98 % against 1.13 % / 1.04 % in least squares (the
  // clean scene: 0.28 % / 0.42 %; the points keep some of the projective
  // fit's bias, which the metric frame cannot undo).
  EXPECT_LE(with_loss.centre, 0.01);
  EXPECT_LE(with_loss.point, 0.015);
  EXPECT_GT(without.centre, 2 * with_loss.centre);
}

// The callback sees every record of the metric bundle adjustment and can stop
// it (Ctrl-C in psfm reconstruct): the current iterate is the result, kAuto's
// second model does not run.
TEST(UpgradeToMetric, CallbackStopsTheBundleAdjustment) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  const Reconstruction projective = Projective(scene.tracks);
  MetricUpgradeOptions options;
  std::vector<int> seen;
  options.callback = [&](const IterationRecord& r) {
    seen.push_back(r.iteration);
    return r.iteration >= 2 ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, scene.tracks, projective.cameras, projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  EXPECT_TRUE(s.user_stopped);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(s.iterations, 2);
  EXPECT_FALSE(s.shared_focal_length);  // kAuto's first model, per frame
  EXPECT_EQ(metric.cameras.size(), static_cast<std::size_t>(scene.tracks.num_frames()));
}

TEST(UpgradeToMetric, BadInputFailsWithAMessage) {
  const SyntheticScene scene = MakeSelfCalibrationScene(GeneralScene(), 3);
  Points4 points = HomogeneousPoints(scene.points);
  MetricReconstruction metric;
  metric.cameras.resize(2);
  {
    Cameras two(scene.cameras.begin(), scene.cameras.begin() + 2);
    const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, two, points, &metric);
    EXPECT_FALSE(s.success);
    EXPECT_THAT(s.message, ::testing::HasSubstr("2 cameras for 10 frames"));
    EXPECT_TRUE(HasWarning(s, "metric_upgrade_failed"));
    EXPECT_TRUE(metric.cameras.empty());
  }
  {
    Cameras nan = scene.cameras;
    nan[4](1, 2) = std::numeric_limits<double>::quiet_NaN();
    const MetricUpgradeSummary s = UpgradeToMetric({}, scene.tracks, nan, points, &metric);
    EXPECT_FALSE(s.success);
    EXPECT_THAT(s.message, ::testing::HasSubstr("camera 4 is not finite"));
  }
  {
    const MetricUpgradeSummary s =
        UpgradeToMetric({}, scene.tracks, scene.cameras, points.leftCols(5), &metric);
    EXPECT_FALSE(s.success);
    EXPECT_THAT(s.message, ::testing::HasSubstr("points for 200 tracks"));
  }
  {
    std::vector<Observation> obs;
    for (const Observation& o : scene.tracks.observations()) {
      if (o.frame < 2) obs.push_back(o);
    }
    const Tracks two_frames(2, scene.tracks.num_tracks(), obs);
    Cameras two(scene.cameras.begin(), scene.cameras.begin() + 2);
    const MetricUpgradeSummary s = UpgradeToMetric({}, two_frames, two, points, &metric);
    EXPECT_FALSE(s.success);
    EXPECT_THAT(s.message, ::testing::HasSubstr("at least 3 frames"));
  }
  {
    MetricUpgradeOptions options;
    options.image_sizes = {{800, 600}};
    const MetricUpgradeSummary s = UpgradeToMetric(options, scene.tracks, scene.cameras, points, &metric);
    EXPECT_FALSE(s.success);
    EXPECT_THAT(s.message, ::testing::HasSubstr("image_sizes has 1 entries for 10 frames"));
  }
  MetricUpgradeOptions bad;
  bad.skew_sigma = -1;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("skew_sigma"));
  EXPECT_THROW(UpgradeToMetric(bad, scene.tracks, scene.cameras, points, &metric), UsageError);
}

TEST(UpgradeToMetric, NamesOfTheFocalLengthModels) {
  FocalLengthModel m = FocalLengthModel::kAuto;
  EXPECT_TRUE(ParseFocalLengthModel("per-frame", &m));
  EXPECT_EQ(m, FocalLengthModel::kPerFrame);
  EXPECT_STREQ(ToString(FocalLengthModel::kShared), "shared");
  EXPECT_TRUE(ParseFocalLengthModel("per-camera", &m));
  EXPECT_EQ(m, FocalLengthModel::kPerCamera);
  EXPECT_FALSE(ParseFocalLengthModel("fixed", &m));
}

// ---- real sets --------------------------------------------------------------

Points3 ReadPoints(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  Result<Points3> p = io::ParseOxfordPoints(text.str(), path);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? *p : Points3();
}

struct RealSet {
  const char* name;
  const char* tracks;
  const char* cameras;
  const char* points;  // nullptr: none
  int width, height;
  double max_centre, max_point;  // goals; 0 = none
  // Expected to be flagged near-critical. House and Merton I: yes, their true
  // motion is a rotation about one axis (the score of the ground-truth
  // rotations is 0.016 and 0.020 < 0.1), which the priors still resolve.
  bool critical;
};

class RealSets : public ::testing::TestWithParam<RealSet> {};

TEST_P(RealSets, StaysWithinItsBounds) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.tracks);
  PSFM_REQUIRE_SHARED_DATA(set.cameras);
  Result<Tracks> tracks = testing::ReadSharedTracks(set.tracks);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Result<Cameras> read_cameras = io::ReadCameras(testing::SharedDataPath(set.cameras));
  ASSERT_TRUE(read_cameras.ok()) << read_cameras.status().ToString();
  Cameras truth_cameras = *read_cameras;
  ASSERT_EQ(static_cast<int>(truth_cameras.size()), tracks->num_frames());
  Points3 truth;
  if (set.points) {
    PSFM_REQUIRE_SHARED_DATA(set.points);
    const Points3 all = ReadPoints(testing::SharedDataPath(set.points));
    truth.resize(3, tracks->num_tracks());
    for (int t = 0; t < tracks->num_tracks(); ++t) {
      const std::int64_t label = tracks->track_label(t);
      ASSERT_LT(label, all.cols());
      truth.col(t) = all.col(label);
    }
    if (TruthFrameIsMirrored(truth_cameras, truth)) {
      std::cout << set.name << ": the ground truth is left-handed (aligned by a reflection)\n";
    }
  }
  const Reconstruction projective = Projective(*tracks);
  MetricUpgradeOptions options;
  options.image_sizes.assign(tracks->num_frames(), {set.width, set.height});
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, *tracks, projective.cameras, projective.points, &metric);
  ASSERT_TRUE(s.success) << s.message;
  const Errors errors = ErrorsAgainst(metric, truth_cameras, set.points ? &truth : nullptr);
  const double centre = errors.centre, point = errors.point;
  Print(set.name, s, centre, point);
  std::cout << std::setprecision(6) << "  centre error " << centre << ", point error " << point << "\n";
  for (size_t i = 0; i < metric.cameras.size(); ++i) {
    std::cout << "  frame " << i << ": f " << s.focal_length_px[i] << ", skew " << s.skew[i]
              << ", aspect " << s.aspect_ratio[i] << ", principal point offset "
              << s.principal_point_offset_px[i] << " px\n";
  }
  if (set.max_centre > 0) {
    EXPECT_LE(centre, set.max_centre);
  }
  if (set.max_point > 0) {
    EXPECT_LE(point, set.max_point);
  }
  EXPECT_EQ(HasWarning(s, "near_critical_motion"), set.critical) << s.BriefReport();
}

INSTANTIATE_TEST_SUITE_P(
    Oxford, RealSets,
    ::testing::Values(
        // The goals: house <= 5 % centre and <= 3 % point error,
        // Merton I <= 3 % and <= 4.5 %. Measured 4.63 % / 2.56 % and 2.25 % /
        // 2.57 % (least squares in the metric bundle adjustment: 5.0006 % /
        // 2.59 % for the house, docs/metric_upgrade.md).
        RealSet{"house", "oxford_house/house.measurements.txt", "oxford_house/house_cameras.txt",
                "oxford_house/raw/3D/house.p3d", 768, 576, 0.05, 0.03, true},
        RealSet{"merton1", "oxford_merton1/merton_1.measurements.txt",
                "oxford_merton1/merton1_cameras.txt", "oxford_merton1/raw/3D/p3d", 1024, 768, 0.03,
                0.045, true}),
    [](const auto& info) { return std::string(info.param.name); });

// The trimmed dinosaur, a turntable seen from far: the priors cannot fix its
// metric frame (an unconstrained upgrade gives focal lengths of 30-70 px and a
// third of the points behind the cameras). The upgrade must fail, keeping the
// projective result, and say that the motion is near-critical: its camera
// centres are coplanar to 0.033 in the points' frame.
TEST(UpgradeToMetricRealSets, DinosaurTrimmedFailsAsNearCritical) {
  const char* path = "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt";
  PSFM_REQUIRE_SHARED_DATA(path);
  Result<Tracks> tracks = testing::ReadSharedTracks(path);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  const Reconstruction projective = Projective(*tracks);
  MetricUpgradeOptions options;
  options.image_sizes.assign(tracks->num_frames(), {720, 576});
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, *tracks, projective.cameras, projective.points, &metric);
  std::cout << s.BriefReport() << "\n";
  EXPECT_FALSE(s.success) << s.BriefReport();
  EXPECT_TRUE(HasWarning(s, "metric_upgrade_failed")) << s.BriefReport();
  EXPECT_TRUE(HasWarning(s, "near_critical_motion")) << s.BriefReport();
  EXPECT_TRUE(metric.cameras.empty());
}

}  // namespace
}  // namespace psfm
