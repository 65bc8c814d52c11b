#include "psfm/initialization/pose_initialization.h"

#include <cmath>
#include <iostream>
#include <limits>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

SyntheticScene SmallRing(double noise_px, std::uint64_t seed) {
  RingSceneOptions ring;
  ring.num_frames = 12;
  ring.num_tracks = 120;
  ring.visible_fraction = 0.4;
  ring.noise_px = noise_px;
  return MakeRingScene(ring, seed);
}

// Gaussian entries in each frame's Hartley coordinates, as `--init random`
// draws them (in pixels a random camera is dominated by its last row, and no
// point is determined: not a start anyone would give).
Cameras RandomCameras(const Tracks& tracks) {
  std::normal_distribution<double> g;
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  Cameras cameras(tracks.num_frames());
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    Mat34 M;
    for (int k = 0; k < 12; ++k) M.data()[k] = g(testing::Rng());
    cameras[f] = normalization.DenormalizeCamera(f, M);
  }
  return cameras;
}

// From random cameras, on noise-free missing data: the continuation ends at a
// projective reconstruction that bundle adjustment takes to zero error.
TEST(PoseInitialization, FromRandomCamerasToTheExactReconstruction) {
  const SyntheticScene scene = SmallRing(0.0, 4);
  Cameras cameras = RandomCameras(scene.tracks);
  Points4 points;
  const PoseInitializationSummary s = RunPoseInitialization({}, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_EQ(s.history.size(), PoseInitializationOptions().eta_schedule.size() + 1);
  EXPECT_EQ(s.tracks_without_point, 0);
  // η = 0.999 is not quite the projective error: about 1e-2 px away from it.
  EXPECT_LT(s.history.back().normalized_cost_px, 0.05) << s.BriefReport();
  BundleAdjustmentOptions ba;
  ba.gauge = Gauge::kFree;
  const BundleAdjustmentSummary b = RunBundleAdjustment(ba, scene.tracks, &cameras, &points);
  ASSERT_TRUE(b.IsSolutionUsable()) << b.message;
  EXPECT_LT(b.final_normalized_cost_px, 1e-6);
}

// The default route from random starts (--init random) on noisy data: at or
// below the cost of the truth, and it says which route it took. Measured: 10
// of seeds 1–10 with the restarts; from single starts (max_starts = 1) 8 of
// 10, the others in local minima of 10–13 px.
TEST(PoseInitialization, RandomStartRouteReachesTheOptimumOfNoisyDataMostly) {
  const SyntheticScene scene = SmallRing(0.5, 5);
  const double truth =
      ReprojectionStats(scene.tracks, scene.cameras, HomogeneousPoints(scene.points)).normalized_cost_px;
  int reached = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    ReconstructionOptions options;
    options.initialization = "random";
    options.seed = seed;
    Reconstruction result;
    const ReconstructionSummary s = Reconstruct(options, scene.tracks, &result);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    EXPECT_THAT(s.route, HasSubstr("random start"));
    ASSERT_EQ(s.stages.size(), 3u);
    EXPECT_EQ(s.stages[1].name, "pose");
    reached += s.final_stats.normalized_cost_px <= truth * (1 + 1e-6);
  }
  std::cout << reached << " of 10 random starts reached the optimum\n";
  EXPECT_GE(reached, 9);  // 10 measured here; one of slack for other CPUs
}

// Restarts keep the lowest final cost and stop once it has been reached twice.
TEST(PoseInitialization, RestartsKeepTheLowestAndStopWhenItRepeats) {
  const SyntheticScene scene = SmallRing(0.5, 5);
  Cameras single = RandomCameras(scene.tracks), multi = single;
  Points4 p1, p2;
  PoseInitializationOptions options;
  const PoseInitializationSummary one = RunPoseInitialization(options, scene.tracks, &single, &p1);
  options.max_starts = 8;
  options.seed = 11;
  const PoseInitializationSummary many = RunPoseInitialization(options, scene.tracks, &multi, &p2);
  ASSERT_TRUE(one.IsSolutionUsable() && many.IsSolutionUsable());
  EXPECT_EQ(one.starts, 1);
  EXPECT_GE(many.starts, 2);
  EXPECT_LE(many.starts, 8);
  EXPECT_LE(many.history.back().normalized_cost_px, one.history.back().normalized_cost_px * (1 + 1e-6));
  EXPECT_NEAR(ReprojectionStats(scene.tracks, multi, p2).normalized_cost_px,
              many.history.back().normalized_cost_px, 1e-9);
}

TEST(PoseInitialization, SameResultTwice) {
  const SyntheticScene scene = SmallRing(0.5, 6);
  const Cameras start = RandomCameras(scene.tracks);
  Cameras c1 = start, c2 = start;
  Points4 p1, p2;
  RunPoseInitialization({}, scene.tracks, &c1, &p1);
  RunPoseInitialization({}, scene.tracks, &c2, &p2);
  for (std::size_t i = 0; i < c1.size(); ++i) EXPECT_EQ(c1[i], c2[i]);
  EXPECT_EQ(p1, p2);
}

TEST(PoseInitialization, OptionsAndBadStartsAreNamed) {
  PoseInitializationOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.eta_schedule = {0.5, 0.1};
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("increase"));
  options.eta_schedule = {1.0};
  EXPECT_FALSE(options.Check(&why));
  options.eta_schedule = {};
  EXPECT_FALSE(options.Check(&why));
  const SyntheticScene scene = SmallRing(0.0, 7);
  Cameras cameras = RandomCameras(scene.tracks);
  cameras[3](1, 2) = std::numeric_limits<double>::quiet_NaN();
  Points4 points;
  const PoseInitializationSummary s = RunPoseInitialization({}, scene.tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("not finite"));
}

}  // namespace
}  // namespace psfm
