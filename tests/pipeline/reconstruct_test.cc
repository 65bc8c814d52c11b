#include "psfm/pipeline/reconstruct.h"

#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

TEST(Reconstruct, AffineOnCompleteSyntheticData) {
  const SyntheticScene scene = MakeMahamudScene({}, 3);
  ReconstructionOptions options;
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

TEST(Reconstruct, OptionsCheckNamesTheProblem) {
  ReconstructionOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.method = "nope";
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("affine"));
  options.method = "affine";
  options.num_threads = 0;
  EXPECT_FALSE(options.Check(&why));
  Reconstruction r;
  EXPECT_THROW(Reconstruct(options, Tracks(), &r), UsageError);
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
