// ReconstructionOptions::outliers on a ring with missing data: wrong matches
// (single observations moved 40 px) and tracks that jump to another point for
// the last third of their frames (RingSceneOptions::jump_fraction). The removal must find them, keep the inliers, and leave the inliers'
// error where the clean run has it.
#include <algorithm>
#include <set>
#include <utility>

#include "psfm/eval/reprojection.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using Cell = std::pair<FrameIndex, TrackIndex>;

RingSceneOptions Ring(double outlier_fraction) {
  RingSceneOptions o;
  o.num_frames = 30;
  o.num_tracks = 400;
  o.visible_fraction = 0.3;
  o.noise_px = 0.5;
  o.outlier_fraction = outlier_fraction;
  o.outlier_px = 40;
  o.jump_fraction = outlier_fraction > 0 ? 0.05 : 0.0;  // every 20th track
  return o;
}

struct Outcome {
  double inlier_mean_px = 0;  // mean error of the true inliers kept, with the result
  std::int64_t found = 0, missed = 0, wrongly_removed = 0;
  ReconstructionSummary summary;
};

Outcome Reconstructed(const Tracks& tracks, const std::set<Cell>& outliers, bool remove) {
  ReconstructionOptions options;
  options.outliers.remove = remove;
  Reconstruction result;
  Outcome outcome;
  outcome.summary = Reconstruct(options, tracks, &result);
  EXPECT_TRUE(outcome.summary.success) << outcome.summary.message;
  std::set<Cell> removed;
  for (std::int64_t k : result.removed_observations) {
    const Observation& o = tracks.observation(k);
    removed.insert({o.frame, o.track});
  }
  double sum = 0;
  std::int64_t count = 0;
  for (const Observation& o : tracks.observations()) {
    const bool is_outlier = outliers.count({o.frame, o.track}) > 0;
    const bool was_removed = removed.count({o.frame, o.track}) > 0;
    outcome.found += is_outlier && was_removed;
    outcome.missed += is_outlier && !was_removed;
    outcome.wrongly_removed += !is_outlier && was_removed;
    // The inliers the result was fitted to; those it removed are counted, and
    // bounded, apart. (Where random outliers thin a jumping track's true part
    // down to its jumped part's size, which is which is a coin toss.)
    if (is_outlier || was_removed) continue;
    const Vec4 X = result.points.col(o.track);
    sum += ReprojectionResidual(o, result.cameras[o.frame], X).norm();
    ++count;
  }
  outcome.inlier_mean_px = sum / static_cast<double>(count);
  return outcome;
}

TEST(OutlierRemoval, FindsWrongMatchesAndJumpingTracksAndKeepsTheInliersError) {
  const SyntheticScene clean_scene = MakeRingScene(Ring(0.0), 3);
  const Outcome clean = Reconstructed(clean_scene.tracks, {}, false);
  for (double fraction : {0.05, 0.10, 0.20}) {
    SCOPED_TRACE("outlier fraction " + std::to_string(fraction));
    const SyntheticScene scene = MakeRingScene(Ring(fraction), 3);
    const std::set<Cell> outliers(scene.outliers.begin(), scene.outliers.end());
    const Tracks& tracks = scene.tracks;
    const Outcome plain = Reconstructed(tracks, outliers, false);
    const Outcome robust = Reconstructed(tracks, outliers, true);
    // Without removal the least-squares fit is pulled off by pixels.
    EXPECT_GT(plain.inlier_mean_px, 2.0 * clean.inlier_mean_px);
    EXPECT_NEAR(robust.inlier_mean_px, clean.inlier_mean_px, 0.05 * clean.inlier_mean_px);
    const double n = static_cast<double>(outliers.size());
    EXPECT_GE(robust.found, 0.98 * n) << robust.missed << " missed";
    // A 4 σ threshold takes a few tails of the inliers too, and orphans.
    EXPECT_LE(robust.wrongly_removed, 0.01 * static_cast<double>(tracks.num_observations()));
    const ReconstructionSummary& s = robust.summary;
    ASSERT_TRUE(s.has_outliers);
    EXPECT_GE(s.outliers.rounds, 1);
    EXPECT_EQ(s.outliers.observations_removed + s.outliers.observations_orphaned,
              robust.found + robust.wrongly_removed);
    EXPECT_GE(s.outliers.tracks_affected, 20);  // the jumping tracks at least
    EXPECT_EQ(s.stages[s.stages.size() - 1].name, "inlier_refinement");
    EXPECT_EQ(s.final_stats.count,
              tracks.num_observations() - robust.found - robust.wrongly_removed);
    EXPECT_THAT(s.route, ::testing::HasSubstr("with outlier removal (cauchy loss"));
    EXPECT_FALSE(s.outliers.listed.empty());
  }
}

// On clean data the removal takes next to nothing and changes the result by
// next to nothing.
TEST(OutlierRemoval, LeavesCleanDataAlmostUntouched) {
  const SyntheticScene scene = MakeRingScene(Ring(0.0), 5);
  const Outcome plain = Reconstructed(scene.tracks, {}, false);
  const Outcome robust = Reconstructed(scene.tracks, {}, true);
  EXPECT_LE(robust.wrongly_removed, 0.005 * static_cast<double>(scene.tracks.num_observations()));
  EXPECT_NEAR(robust.inlier_mean_px, plain.inlier_mean_px, 0.02 * plain.inlier_mean_px);
}

}  // namespace
}  // namespace psfm
