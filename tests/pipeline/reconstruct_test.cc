#include "psfm/pipeline/reconstruct.h"

#include <functional>
#include <utility>
#include <vector>

#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

TEST(Reconstruct, AffineOnCompleteSyntheticData) {
  const SyntheticScene scene = MakeMahamudScene({}, 3);
  ReconstructionOptions options;
  options.method = "affine";
  int calls = 0;
  options.callback = [&](const IterationRecord&) {
    ++calls;
    return CallbackReturn::kContinue;
  };
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct(options, scene.tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(summary.stages.size(), 1u);
  EXPECT_EQ(result.cameras.size(), 10u);
  EXPECT_EQ(result.points.cols(), 30);
  EXPECT_TRUE(summary.has_resected_stats);
  EXPECT_EQ(summary.final_stats.count, scene.tracks.num_observations());
  EXPECT_TRUE(std::isfinite(summary.final_stats.normalized_cost_px));
  EXPECT_THAT(summary.FullReport(), ::testing::HasSubstr("initialization (affine)"));
}

// The default route on complete data: the convergent factorization, then
// bundle adjustment, which ends at or below the factorization's cost and at
// or below the cost of the truth.
TEST(Reconstruct, AutoOnCompleteDataFactorizesThenAdjusts) {
  const SyntheticScene scene = MakeMahamudScene({}, 4);
  ReconstructionOptions options;
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct(options, scene.tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_THAT(summary.route, ::testing::HasSubstr("complete tracks"));
  ASSERT_EQ(summary.stages.size(), 2u);
  EXPECT_EQ(summary.stages[0].method, "factorization");
  EXPECT_EQ(summary.stages[1].name, "bundle_adjustment");
  EXPECT_LE(summary.final_stats.normalized_cost_px,
            summary.stages[0].stats.normalized_cost_px * (1 + 1e-9));
  const double truth =
      ReprojectionStats(scene.tracks, scene.cameras, HomogeneousPoints(scene.points)).normalized_cost_px;
  EXPECT_LE(summary.final_stats.normalized_cost_px, truth * (1 + 1e-6));
}

// Bundle adjustment starts from the lowest normalized cost so far, and says
// so. After the block-wise start (affine blocks, not fitted in pixels) auto
// still runs the bilinear method; after the incremental one it does not.
TEST(Reconstruct, AutoOnMissingDataStartsAdjustmentFromTheBetterStage) {
  RingSceneOptions ring;
  ring.num_frames = 20;
  ring.num_tracks = 300;
  ring.visible_fraction = 0.3;
  ring.noise_px = 1.0;
  const SyntheticScene scene = MakeRingScene(ring, 77);
  {
    Reconstruction result;
    const ReconstructionSummary summary = Reconstruct(ReconstructionOptions(), scene.tracks, &result);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    ASSERT_EQ(summary.stages.size(), 2u);
    EXPECT_EQ(summary.stages[0].method, "incremental");
    EXPECT_THAT(summary.route, ::testing::HasSubstr("the bilinear method is skipped"));
  }
  ReconstructionOptions options;
  options.initialization = "blockwise";
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct(options, scene.tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  ASSERT_EQ(summary.stages.size(), 3u);
  const StageSummary& init = summary.stages[0];
  const StageSummary& bilinear = summary.stages[1];
  const StageSummary& ba = summary.stages[2];
  if (init.stats.normalized_cost_px < bilinear.stats.normalized_cost_px) {
    EXPECT_EQ(ba.start, "initialization");
  } else {
    EXPECT_EQ(ba.start, "");
  }
  EXPECT_LE(summary.final_stats.normalized_cost_px,
            std::min(init.stats.normalized_cost_px, bilinear.stats.normalized_cost_px));
  EXPECT_THAT(summary.FullReport(), ::testing::HasSubstr("route: auto"));
}

// --init random: a seeded start, the same for a seed and different across
// seeds, reported as the initialization stage.
TEST(Reconstruct, RandomInitializationIsSeeded) {
  RingSceneOptions ring;
  ring.num_frames = 10;
  ring.num_tracks = 100;
  ring.visible_fraction = 0.5;
  const SyntheticScene scene = MakeRingScene(ring, 3);
  ReconstructionOptions options;
  options.method = "ba";
  options.initialization = "random";
  options.max_iterations = 0;
  Reconstruction a, b, c;
  options.seed = 7;
  const ReconstructionSummary s = Reconstruct(options, scene.tracks, &a);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.stages[0].method, "random");
  Reconstruct(options, scene.tracks, &b);
  options.seed = 8;
  Reconstruct(options, scene.tracks, &c);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
  for (std::size_t i = 0; i < a.cameras.size(); ++i) EXPECT_EQ(a.cameras[i], b.cameras[i]);
}

// The robustness issue's synthetic case: scene (c), 200 frames, 80 % missing
// data, no noise: the default route reaches the exact reconstruction (about
// 7 s, most of it in the incremental initializer).
TEST(Reconstruct, DefaultRouteIsExactOnALongNoiseFreeSequenceWith80PercentMissing) {
  RingSceneOptions ring;
  ring.num_frames = 200;
  ring.num_tracks = 2000;
  ring.visible_fraction = 0.2;
  ring.noise_px = 0.0;
  const SyntheticScene scene = MakeRingScene(ring, 1);
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct({}, scene.tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_LT(summary.final_stats.normalized_cost_px, 1e-9);
  EXPECT_LT(summary.final_stats.max_px, 1e-8);
}

TEST(Reconstruct, OptionsCheckNamesTheProblem) {
  ReconstructionOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.method = "nope";
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("auto"));
  options.method = "affine";
  options.num_threads = 0;
  EXPECT_FALSE(options.Check(&why));
  Reconstruction r;
  EXPECT_THROW(Reconstruct(options, Tracks(), &r), UsageError);
}

// Each stage's options are checked with the pipeline's, before any stage
// runs, and the refusal names the stage's field.
TEST(Reconstruct, OptionsCheckCoversEveryStagesOptions) {
  const std::vector<std::pair<std::function<void(ReconstructionOptions*)>, std::string>> bad = {
      {[](ReconstructionOptions* o) { o->incremental.growth.min_resection_points = 3; },
       "growth.min_resection_points"},
      {[](ReconstructionOptions* o) { o->blockwise.block_size = 0; }, "Blockwise"},
      {[](ReconstructionOptions* o) { o->two_view.first_frame = -2; }, "TwoView"},
      {[](ReconstructionOptions* o) { o->bilinear.max_iterations = -5; }, "Bilinear"},
      {[](ReconstructionOptions* o) { o->factorization.max_iterations = -5; }, "Factorization"},
  };
  for (const auto& [spoil, named] : bad) {
    ReconstructionOptions options;
    spoil(&options);
    std::string why;
    EXPECT_FALSE(options.Check(&why)) << named;
    EXPECT_THAT(why, ::testing::HasSubstr(named));
  }
}

}  // namespace
}  // namespace psfm

namespace psfm {
namespace {

TEST(Reconstruct, BilinearDefaultSucceedsOnEverySyntheticMissingDataTrial) {
  // A plain pipeline (affine ALS start, bilinear) ended above 2 sigma in 20 %
  // of such trials; the default must not fail any.
  int failures = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    RingSceneOptions ring;
    ring.num_frames = 30;
    ring.num_tracks = 400;
    ring.visible_fraction = 0.25;
    ring.noise_px = 1.0;
    const SyntheticScene scene = MakeRingScene(ring, 500 + seed);
    ReconstructionOptions options;
    options.method = "bilinear";
    Reconstruction result;
    const ReconstructionSummary summary = Reconstruct(options, scene.tracks, &result);
    ASSERT_TRUE(summary.IsSolutionUsable()) << seed << ": " << summary.message;
    const bool failed = !(summary.final_stats.normalized_cost_px <= 2.0 * ring.noise_px);
    failures += failed;
    EXPECT_FALSE(failed) << "seed " << seed << ": " << summary.BriefReport();
    for (const Warning& w : summary.warnings) EXPECT_NE(w.code, "trivial_solution") << w.message;
  }
  EXPECT_EQ(failures, 0);
}

}  // namespace
}  // namespace psfm
