// The pipeline with radial distortion (issue "Real lenses"): a ring seen
// through known lenses reconstructed from tracks that say nothing about them
// (--distortion per-frame and shared) reaches the noise level and finds the
// lenses; "auto" fits per frame exactly when the input describes its lenses;
// with "none" such an input is undistorted once, as before; on Ladybug (BAL,
// read raw), the default beats the undistorted pinhole optimum.
#include <cmath>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

struct LensScene {
  SyntheticScene scene;  // its tracks without lens information
  std::vector<RadialDistortion> lenses;
  double truth_px = 0;   // the true cameras, points and lenses
};

// 30 frames around a ball that fills most of the image (ρ up to about 0.7).
RingSceneOptions LensRing() {
  RingSceneOptions ring;
  ring.num_frames = 30;
  ring.num_tracks = 600;
  ring.visible_fraction = 0.35;
  ring.ring_radius = 2.2;
  ring.focal_px = 900;
  ring.visibility = RingVisibility::kTrackerLifetime;
  return ring;
}

// The ring through one lens with k1 = −0.25 (about 30 px at the edge of the
// points).
LensScene MakeLensScene(std::uint64_t seed) {
  const RingSceneOptions ring = LensRing();
  LensScene s;
  s.lenses.assign(30, ImageLens(ring.image_size, ring.image_size, -0.25, 0.02));
  s.scene = WithLenses(MakeRingScene(ring, seed), s.lenses, seed);
  s.truth_px = ReprojectionStats(s.scene.tracks, s.scene.cameras, HomogeneousPoints(s.scene.points),
                                 s.lenses)
                   .normalized_cost_px;
  std::vector<FrameInfo> infos = s.scene.tracks.frame_infos();
  for (FrameInfo& info : infos) info.lens.reset();
  s.scene.tracks.set_frame_infos(std::move(infos));
  return s;
}

TEST(ReconstructWithDistortion, FindsTheLensesFromTracksThatDoNotDescribeThem) {
  const LensScene s = MakeLensScene(31);
  for (const char* model : {"per-frame", "shared"}) {
    ReconstructionOptions options;
    options.distortion = model;
    Reconstruction result;
    const ReconstructionSummary summary = Reconstruct(options, s.scene.tracks, &result);
    ASSERT_TRUE(summary.success) << model << ": " << summary.message;
    EXPECT_THAT(summary.route, HasSubstr("radial distortion")) << summary.route;
    // At the noise level (below the truth: the fit has parameters to spend).
    EXPECT_LT(summary.final_stats.normalized_cost_px, s.truth_px) << model;
    ASSERT_EQ(result.lenses.size(), 30u);
    for (const RadialDistortion& lens : result.lenses) {
      EXPECT_NEAR(lens.k1, -0.25, 0.03) << model;
      EXPECT_EQ(lens.centre, Vec2(499.5, 499.5)) << "about the image centre";
    }
    // The reported errors are in the observed pixels, through the lenses.
    EXPECT_NEAR(summary.final_stats.normalized_cost_px,
                ReprojectionStats(s.scene.tracks, result.cameras, result.points, result.lenses)
                    .normalized_cost_px,
                1e-9);
    EXPECT_TRUE(summary.has_distortion);
    EXPECT_FALSE(summary.distortion.from_input);
  }
  // The pinhole model on the same tracks cannot reach the noise.
  Reconstruction pinhole;
  const ReconstructionSummary none = Reconstruct({}, s.scene.tracks, &pinhole);
  ASSERT_TRUE(none.success) << none.message;
  EXPECT_GT(none.final_stats.normalized_cost_px, 2 * s.truth_px);
  EXPECT_TRUE(pinhole.lenses.empty());
  EXPECT_FALSE(none.has_distortion);
}

TEST(ReconstructWithDistortion, AutoFitsPerFrameWhenTheInputDescribesItsLenses) {
  LensScene s = MakeLensScene(32);
  // The input's lenses, a little off the truth: auto fits them per frame.
  std::vector<FrameInfo> infos = s.scene.tracks.frame_infos();
  for (FrameInfo& info : infos) info.lens = ImageLens(1000, 1000, -0.2, 0.0);
  s.scene.tracks.set_frame_infos(infos);
  Reconstruction fitted;
  const ReconstructionSummary summary = Reconstruct({}, s.scene.tracks, &fitted);
  ASSERT_TRUE(summary.success) << summary.message;
  EXPECT_EQ(summary.distortion.model, DistortionModel::kPerFrame);
  EXPECT_TRUE(summary.distortion.from_input);
  EXPECT_EQ(summary.distortion.start[0].k1, -0.2);
  EXPECT_LT(summary.final_stats.normalized_cost_px, s.truth_px);
  EXPECT_NEAR(fitted.lenses[7].k1, -0.25, 0.03);

  // "none": the input's lenses undistort the tracks once and stay.
  ReconstructionOptions options;
  options.distortion = "none";
  Reconstruction held;
  const ReconstructionSummary h = Reconstruct(options, s.scene.tracks, &held);
  ASSERT_TRUE(h.success) << h.message;
  EXPECT_EQ(h.distortion.model, DistortionModel::kNone);
  EXPECT_EQ(held.lenses[7].k1, -0.2);
  EXPECT_GT(h.final_stats.normalized_cost_px, summary.final_stats.normalized_cost_px);
  EXPECT_THAT(h.route, HasSubstr("undistorted by the input's lenses"));
}

// Two physical cameras (input camera ids 1 and 2, as a COLMAP database gives
// them) with different lenses: auto fits one lens per camera, shared by its
// frames, and finds both.
TEST(ReconstructWithDistortion, AutoFitsALensPerInputCamera) {
  const RingSceneOptions ring = LensRing();
  std::vector<RadialDistortion> truth;
  for (int f = 0; f < 30; ++f) {
    truth.push_back(ImageLens(ring.image_size, ring.image_size, f % 2 == 0 ? -0.25 : -0.1, 0.0));
  }
  SyntheticScene scene = WithLenses(MakeRingScene(ring, 33), truth, 33);
  std::vector<FrameInfo> infos = scene.tracks.frame_infos();
  for (std::size_t f = 0; f < infos.size(); ++f) {
    infos[f].camera_id = 1 + static_cast<int>(f % 2);
    infos[f].lens = ImageLens(ring.image_size, ring.image_size, f % 2 == 0 ? -0.2 : -0.05, 0.0);
  }
  scene.tracks.set_frame_infos(infos);
  Reconstruction fitted;
  const ReconstructionSummary summary = Reconstruct({}, scene.tracks, &fitted);
  ASSERT_TRUE(summary.success) << summary.message;
  EXPECT_EQ(summary.distortion.model, DistortionModel::kPerCamera);
  EXPECT_THAT(summary.route, HasSubstr("radial distortion per input camera"));
  ASSERT_EQ(fitted.lenses.size(), 30u);
  for (std::size_t f = 0; f < 30; ++f) {
    EXPECT_NEAR(fitted.lenses[f].k1, truth[f].k1, 0.01) << "frame " << f;
    EXPECT_EQ(fitted.lenses[f].k1, fitted.lenses[f % 2].k1) << "one lens per camera";
    EXPECT_EQ(fitted.lenses[f].k2, fitted.lenses[f % 2].k2);
  }
  const double truth_px = ReprojectionStats(scene.tracks, scene.cameras,
                                            HomogeneousPoints(scene.points), truth)
                              .normalized_cost_px;
  EXPECT_LT(summary.final_stats.normalized_cost_px, truth_px);
}

TEST(ReconstructWithDistortion, HoldsTheLensOfFramesThatCannotDetermineIt) {
  // A long focal length puts every point near the image centre (ρ < 0.15):
  // no lens can be told from the noise there, so it stays at none, with a
  // warning that says why, and the result is the pinhole one.
  RingSceneOptions ring;
  ring.num_frames = 20;
  ring.num_tracks = 400;
  ring.visible_fraction = 0.35;
  ring.focal_px = 150;
  const SyntheticScene scene = MakeRingScene(ring, 33);
  ReconstructionOptions options;
  options.distortion = "per-frame";
  Reconstruction result;
  const ReconstructionSummary s = Reconstruct(options, scene.tracks, &result);
  ASSERT_TRUE(s.success) << s.message;
  bool warned = false;
  for (const Warning& w : s.warnings) {
    if (w.code != "lens_undetermined") continue;
    warned = true;
    EXPECT_THAT(w.message, HasSubstr("points within rho"));
    EXPECT_THAT(w.message, HasSubstr("held where they start (no distortion)"));
  }
  EXPECT_TRUE(warned);
  EXPECT_EQ(s.distortion.held.size(), 20u);
  for (const RadialDistortion& lens : result.lenses) EXPECT_EQ(lens.k1, 0.0);
  Reconstruction pinhole;
  const ReconstructionSummary p = Reconstruct({}, scene.tracks, &pinhole);
  EXPECT_NEAR(s.final_stats.normalized_cost_px, p.final_stats.normalized_cost_px, 1e-9);
}

TEST(ReconstructWithDistortion, TheMetricUpgradeFitsTheLensesToo) {
  // The metric bundle adjustment moves the lens with K, R, t: the result is
  // metric, at the noise level in the observed pixels, with the lens found.
  const LensScene s = MakeLensScene(34);
  ReconstructionOptions options;
  options.distortion = "shared";
  options.metric = true;
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct(options, s.scene.tracks, &result);
  ASSERT_TRUE(summary.success) << summary.message;
  ASSERT_TRUE(result.is_metric) << summary.metric.message;
  ASSERT_EQ(summary.stages.back().name, "metric_upgrade");
  EXPECT_LT(summary.final_stats.normalized_cost_px, 1.02 * s.truth_px);
  ASSERT_EQ(result.metric.lenses.size(), 30u);
  EXPECT_EQ(result.lenses[3].k1, result.metric.lenses[3].k1) << "the result's lenses are the metric ones";
  EXPECT_NEAR(result.lenses[3].k1, -0.25, 0.01);
  // The errors the summary gives are those of the metric cameras through these lenses.
  EXPECT_NEAR(summary.final_stats.normalized_cost_px,
              ReprojectionStats(s.scene.tracks, result.cameras, result.points, result.lenses)
                  .normalized_cost_px,
              1e-9);
}

TEST(ReconstructWithDistortion, RefusesAnUnknownModel) {
  ReconstructionOptions options;
  options.distortion = "radial";
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("unknown distortion 'radial'"));
}

TEST(ReconstructWithDistortion, LadybugByDefaultFitsEachCamerasLens) {
  PSFM_REQUIRE_SHARED_DATA("bal_ladybug49/problem-49-7776-pre.txt.bz2");
  Result<RawTracks> raw =
      io::ReadRawTracks(testing::SharedDataPath("bal_ladybug49/problem-49-7776-pre.txt.bz2"));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Reconstruction result;
  const ReconstructionSummary fitted = Reconstruct({}, *tracks, &result);
  ASSERT_TRUE(fitted.success) << fitted.message;
  // Measured: 0.539339 px per frame against 0.554324 with the file's lenses
  // held (the optimum docs/benchmarks.md lists for the undistorted set).
  EXPECT_NEAR(fitted.final_stats.normalized_cost_px, 0.539339, 1e-5);
  ReconstructionOptions options;
  options.distortion = "none";
  const ReconstructionSummary held = Reconstruct(options, *tracks, &result);
  ASSERT_TRUE(held.success) << held.message;
  EXPECT_NEAR(held.final_stats.normalized_cost_px, 0.554324, 1e-6);
}

}  // namespace
}  // namespace psfm
