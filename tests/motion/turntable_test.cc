// Circular motion (motion/turntable.h): the fit finds the axis and the angles
// of exact turntable cameras seen through any projective frame; the
// refinement holds noisy near-affine turntables closer to the truth than the
// free model; other motions and bad input are refused with a message; the
// pipeline stage, with the weak-frame path.
#include <cmath>
#include <random>

#include "psfm/eval/ground_truth.h"
#include "psfm/eval/reprojection.h"
#include "psfm/motion/turntable.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

SyntheticScene Turntable(int frames, double noise_px, double focal_px, double distance,
                         std::uint64_t seed) {
  SelfCalibrationSceneOptions o;
  o.motion = SelfCalibrationSceneOptions::Motion::kTurntable;
  o.num_frames = frames;
  o.num_points = 150;
  o.turntable_step_deg = 10;
  o.focal_px = focal_px;
  o.camera_distance = distance;
  o.noise_px = noise_px;
  return MakeSelfCalibrationScene(o, seed);
}

Points4 Homogeneous(const Points3& X) {
  Points4 P(4, X.cols());
  P.topRows<3>() = X;
  P.row(3).setOnes();
  return P;
}

// A random, well-conditioned projective frame change.
Mat4 RandomFrame(std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::normal_distribution<double> g(0.0, 0.3);
  Mat4 H = Mat4::Identity();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) H(i, j) += g(rng);
  }
  return H;
}

double Centres(const Cameras& cameras, const Points4& points, const Cameras& truth) {
  const Result<GroundTruthEvaluation> e = EvaluateProjective(cameras, points, truth);
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  return e.ok() ? e->camera_centre_error_rel : 1e9;
}

TEST(FitTurntable, FindsTheAxisAndAnglesThroughAnyProjectiveFrame) {
  const SyntheticScene scene = Turntable(12, 0.0, 900, 4.0, 3);
  const Mat4 H = RandomFrame(7);
  Cameras cameras;
  for (const Mat34& P : scene.cameras) cameras.push_back(2.5 * P * H);
  const Points4 points = H.inverse() * Homogeneous(scene.points);
  const Result<TurntableFit> fit = FitTurntable({}, scene.tracks, cameras, points);
  ASSERT_TRUE(fit.ok()) << fit.status().ToString();
  EXPECT_LT(fit->axis_residual, 1e-9);
  EXPECT_LT(fit->plane_residual, 1e-9);
  EXPECT_LT(fit->ellipse_residual, 1e-9);
  ASSERT_EQ(fit->model.angles_rad.size(), 12u);
  EXPECT_EQ(fit->model.angles_rad[0], 0.0);
  for (std::size_t f = 1; f < 12; ++f) {
    EXPECT_NEAR(fit->model.angles_rad[f] - fit->model.angles_rad[f - 1], 10 * kPi / 180, 1e-8)
        << "frame " << f;
  }
  // The model reproduces every projection.
  const Points4 model_points = fit->frame.inverse() * points;
  const ErrorStats stats = ReprojectionStats(scene.tracks, fit->model.cameras(), model_points);
  EXPECT_LT(stats.max_px, 1e-6);
}

// A near-affine turntable (focal length 6000 px, the camera far away, as on
// the dinosaur): the free model's centres move far along its weak directions
// with 0.5 px of noise; the turntable model keeps them close.
TEST(RefineTurntable, HoldsANearAffineTurntableCloserThanTheFreeModel) {
  const SyntheticScene scene = Turntable(36, 0.5, 6000, 25.0, 11);
  Reconstruction free;
  ASSERT_TRUE(Reconstruct({}, scene.tracks, &free).IsSolutionUsable());
  const double free_error = Centres(free.cameras, free.points, scene.cameras);
  Cameras cameras = free.cameras;
  Points4 points = free.points;
  TurntableModel model;
  const TurntableSummary s = RefineTurntable({}, scene.tracks, &cameras, &points, &model);
  ASSERT_TRUE(s.success) << s.message;
  const double turntable_error = Centres(cameras, points, scene.cameras);
  std::cout << "centre error: free " << free_error << ", turntable " << turntable_error << "; "
            << s.BriefReport() << "\n";
  EXPECT_LT(turntable_error, 0.02);
  EXPECT_LT(turntable_error, 0.5 * free_error);
  // One more parameter per frame than the truth's angle would fit the noise
  // better; the model costs little over the free fit.
  EXPECT_LT(s.final_stats.normalized_cost_px, 1.05 * s.input_stats.normalized_cost_px);
  EXPECT_NEAR(s.final_stats.normalized_cost_px, 0.5, 0.05);
  ASSERT_EQ(s.angles_deg.size(), 36u);
  for (std::size_t f = 1; f < 36; ++f) EXPECT_NEAR(s.angles_deg[f] - s.angles_deg[f - 1], 10.0, 0.2);
  // The returned cameras are the model's.
  for (std::size_t f = 0; f < 36; ++f) {
    EXPECT_LT((cameras[f] - model.Camera(static_cast<FrameIndex>(f))).norm(), 1e-12 * model.A.norm());
  }
}

// Five cameras, the fewest: the conic through their five points is exact.
TEST(FitTurntable, FiveCamerasAreEnough) {
  const SyntheticScene scene = Turntable(5, 0.0, 900, 4.0, 4);
  const Result<TurntableFit> fit =
      FitTurntable({}, scene.tracks, scene.cameras, Homogeneous(scene.points));
  ASSERT_TRUE(fit.ok()) << fit.status().ToString();
  for (std::size_t f = 1; f < 5; ++f) {
    EXPECT_NEAR(fit->model.angles_rad[f] - fit->model.angles_rad[f - 1], 10 * kPi / 180, 1e-8);
  }
}

TEST(FitTurntable, RefusesOtherMotions) {
  SelfCalibrationSceneOptions o;
  o.num_frames = 10;
  o.noise_px = 0.3;
  const SyntheticScene scene = MakeSelfCalibrationScene(o, 5);
  const Result<TurntableFit> fit =
      FitTurntable({}, scene.tracks, scene.cameras, Homogeneous(scene.points));
  ASSERT_FALSE(fit.ok());
  EXPECT_THAT(fit.status().message(), HasSubstr("do not turn about one axis"));
  // The pipeline keeps the projective result and says why.
  ReconstructionOptions options;
  options.motion = MotionModel::kTurntable;
  Reconstruction r;
  const ReconstructionSummary s = Reconstruct(options, scene.tracks, &r);
  ASSERT_TRUE(s.IsSolutionUsable());
  EXPECT_FALSE(r.is_turntable);
  EXPECT_TRUE(s.has_turntable);
  EXPECT_FALSE(s.turntable.success);
  bool warned = false;
  for (const Warning& w : s.warnings) warned |= w.code == "turntable_failed";
  EXPECT_TRUE(warned);
  EXPECT_NE(s.stages.back().name, "turntable");
}

TEST(FitTurntable, BadInput) {
  const SyntheticScene scene = Turntable(6, 0.0, 900, 4.0, 2);
  const Points4 points = Homogeneous(scene.points);
  Cameras four(scene.cameras.begin(), scene.cameras.begin() + 4);
  four.push_back(Mat34::Constant(std::nan("")));
  four.push_back(Mat34::Zero());
  const Result<TurntableFit> fit = FitTurntable({}, scene.tracks, four, points);
  ASSERT_FALSE(fit.ok());
  EXPECT_THAT(fit.status().message(), HasSubstr("at least 5 cameras"));
  EXPECT_THAT(fit.status().message(), HasSubstr("has 4"));

  TurntableOptions bad;
  std::string why;
  bad.max_axis_residual = 0;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, HasSubstr("max_axis_residual"));
  bad = TurntableOptions();
  bad.max_cost_growth = 0.5;
  EXPECT_FALSE(bad.Check(&why));
  ReconstructionOptions options;
  options.turntable.loss_scale_px = -1;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("loss_scale_px"));
  Cameras cameras = scene.cameras;
  Points4 wrong(4, 3);
  EXPECT_THROW(RefineTurntable({}, scene.tracks, &cameras, &wrong), UsageError);

  MotionModel m = MotionModel::kGeneral;
  EXPECT_TRUE(ParseMotionModel("turntable", &m));
  EXPECT_EQ(m, MotionModel::kTurntable);
  EXPECT_FALSE(ParseMotionModel("circle", &m));
  EXPECT_STREQ(ToString(MotionModel::kGeneral), "general");
}

// The pipeline's stage, and a frame too weak for a camera: its angle is NaN,
// the others keep theirs by the input's frame numbers.
TEST(ReconstructTurntable, StageAndWeakFrames) {
  const SyntheticScene scene = Turntable(12, 0.3, 900, 4.0, 9);
  std::vector<Observation> observations;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame != 4 || o.track < 3) observations.push_back(o);
  }
  const Tracks tracks(scene.tracks.num_frames(), scene.tracks.num_tracks(), observations);
  ReconstructionOptions options;
  options.motion = MotionModel::kTurntable;
  Reconstruction r;
  const ReconstructionSummary s = Reconstruct(options, tracks, &r);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_TRUE(r.is_turntable) << s.turntable.message;
  EXPECT_EQ(s.stages.back().name, "turntable");
  ASSERT_EQ(r.turntable.angles_rad.size(), 12u);
  ASSERT_EQ(s.turntable.angles_deg.size(), 12u);
  EXPECT_TRUE(std::isnan(r.turntable.angles_rad[4]));
  EXPECT_TRUE(std::isnan(s.turntable.angles_deg[4]));
  EXPECT_NEAR(s.turntable.angles_deg[5] - s.turntable.angles_deg[3], 20.0, 0.5);
  EXPECT_NEAR(s.turntable.angles_deg[11] - s.turntable.angles_deg[10], 10.0, 0.5);
  EXPECT_TRUE(r.cameras[4].array().isNaN().all());
  for (std::size_t f = 0; f < 12; ++f) {
    if (f == 4) continue;
    EXPECT_LT((r.cameras[f] - r.turntable.Camera(static_cast<FrameIndex>(f))).norm(),
              1e-12 * r.turntable.A.norm());
  }
}

TEST(ReconstructTurntable, FitsTheLensWithTheCircularMotion) {
  // A turntable seen through one lens (k1 −0.2 in half-diagonals), tracks
  // without lens information: with --distortion shared the turntable's bundle
  // adjustment moves the lens with A and the angles, at the noise level in
  // the observed pixels; the same without the lens cannot get there.
  SyntheticScene scene = Turntable(12, 0.3, 900, 4.0, 10);
  const int size = scene.image_width;
  std::vector<RadialDistortion> lenses(12, ImageLens(size, scene.image_height, -0.2, 0.0));
  scene = WithLenses(std::move(scene), lenses, 10);
  std::vector<FrameInfo> infos = scene.tracks.frame_infos();
  for (FrameInfo& info : infos) info.lens.reset();
  scene.tracks.set_frame_infos(infos);
  const double truth = ReprojectionStats(scene.tracks, scene.cameras, Homogeneous(scene.points), lenses)
                           .normalized_cost_px;
  ReconstructionOptions options;
  options.motion = MotionModel::kTurntable;
  options.distortion = "shared";
  Reconstruction r;
  const ReconstructionSummary s = Reconstruct(options, scene.tracks, &r);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_TRUE(r.is_turntable) << s.turntable.message;
  ASSERT_EQ(s.turntable.lenses.size(), 12u);
  EXPECT_EQ(r.lenses[5].k1, s.turntable.lenses[5].k1);
  EXPECT_NEAR(r.lenses[5].k1, -0.2, 0.02);
  EXPECT_LT(s.final_stats.normalized_cost_px, 1.05 * truth);
  EXPECT_NEAR(s.final_stats.normalized_cost_px,
              ReprojectionStats(scene.tracks, r.cameras, r.points, r.lenses).normalized_cost_px, 1e-9);
  options.distortion = "none";
  Reconstruction pinhole;
  const ReconstructionSummary p = Reconstruct(options, scene.tracks, &pinhole);
  ASSERT_TRUE(p.IsSolutionUsable()) << p.message;
  EXPECT_GT(p.final_stats.normalized_cost_px, 1.5 * s.final_stats.normalized_cost_px);
}

}  // namespace
}  // namespace psfm
