#include "psfm/initialization/pose_initialization.h"

#include <cmath>
#include <limits>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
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

Cameras RandomCameras(int frames) {
  std::normal_distribution<double> g;
  Cameras cameras(frames);
  for (Mat34& M : cameras) {
    for (int k = 0; k < 12; ++k) M.data()[k] = 300.0 * g(testing::Rng());
  }
  return cameras;
}

// From random cameras, on noise-free missing data: the continuation ends at a
// projective reconstruction that bundle adjustment takes to zero error.
TEST(PoseInitialization, FromRandomCamerasToTheExactReconstruction) {
  const SyntheticScene scene = SmallRing(0.0, 4);
  Cameras cameras = RandomCameras(scene.tracks.num_frames());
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

// The default route from a random start (--init random) on noisy data: at or
// below the cost of the truth, and it says which route it took.
TEST(PoseInitialization, RandomStartRouteReachesTheOptimumOfNoisyData) {
  const SyntheticScene scene = SmallRing(0.5, 5);
  const double truth =
      ReprojectionStats(scene.tracks, scene.cameras, HomogeneousPoints(scene.points)).normalized_cost_px;
  for (std::uint64_t seed : {1, 2, 3}) {
    ReconstructionOptions options;
    options.initialization = "random";
    options.seed = seed;
    Reconstruction result;
    const ReconstructionSummary s = Reconstruct(options, scene.tracks, &result);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    EXPECT_THAT(s.route, HasSubstr("random start"));
    ASSERT_EQ(s.stages.size(), 3u);
    EXPECT_EQ(s.stages[1].name, "pose");
    EXPECT_LE(s.final_stats.normalized_cost_px, truth * (1 + 1e-6)) << "seed " << seed;
  }
}

TEST(PoseInitialization, SameResultTwice) {
  const SyntheticScene scene = SmallRing(0.5, 6);
  const Cameras start = RandomCameras(scene.tracks.num_frames());
  Cameras c1 = start, c2 = start;
  Points4 p1, p2;
  RunPoseInitialization({}, scene.tracks, &c1, &p1);
  RunPoseInitialization({}, scene.tracks, &c2, &p2);
  for (std::size_t i = 0; i < c1.size(); ++i) EXPECT_EQ(c1[i], c2[i]);
  EXPECT_TRUE(p1.isApprox(p2, 0.0) || p1 == p2);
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
  Cameras cameras = RandomCameras(scene.tracks.num_frames());
  cameras[3](1, 2) = std::numeric_limits<double>::quiet_NaN();
  Points4 points;
  const PoseInitializationSummary s = RunPoseInitialization({}, scene.tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("not finite"));
}

}  // namespace
}  // namespace psfm
