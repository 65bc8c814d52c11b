#include "psfm/initialization/sequential_initialization.h"

#include <cmath>
#include <random>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/eval/reprojection.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/pipeline/repair.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

// The video ring of issue "Video-length sequences" scaled down: `frames`
// cameras closing a 360° loop, `per_frame` tracks visible in each, every track
// seen in about `length` consecutive frames.
SyntheticScene VideoRing(int frames, int per_frame, double length, double noise_px = 0.5,
                         std::uint64_t seed = 1) {
  RingSceneOptions options;
  options.num_frames = frames;
  options.num_tracks = static_cast<int>(std::lround(frames * per_frame / length));
  options.visible_fraction = static_cast<double>(per_frame) / options.num_tracks;
  options.noise_px = noise_px;
  return MakeRingScene(options, seed);
}

// Two video rings of `frames` frames each, one after the other, sharing no
// track: the sequence is disconnected at frame `frames`.
Tracks TwoRingsSharingNoTrack(int frames) {
  const SyntheticScene a = VideoRing(frames, 100, 20), b = VideoRing(frames, 100, 20, 0.5, 2);
  std::vector<Observation> obs(a.tracks.observations().begin(), a.tracks.observations().end());
  for (Observation o : b.tracks.observations()) {
    o.frame += a.tracks.num_frames();
    o.track += a.tracks.num_tracks();
    obs.push_back(o);
  }
  return Tracks(2 * frames, a.tracks.num_tracks() + b.tracks.num_tracks(), std::move(obs));
}

// The optimum: bundle adjustment from the true cameras and points.
double Optimum(const SyntheticScene& scene) {
  Cameras cameras = scene.cameras;
  Points4 points(4, scene.points.cols());
  points.topRows<3>() = scene.points;
  points.row(3).setOnes();
  BundleAdjustmentOptions options;
  // A loop: a coarse space per track length, or CG crawls; the comparisons
  // need the optimum to 1e-4, not to the default's 1e-10.
  options.coarse_segment_frames = 20;
  options.function_tolerance = 1e-8;
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  EXPECT_TRUE(s.IsSolutionUsable()) << s.message;
  return s.final_normalized_cost_px;
}

TEST(LooksLikeVideoSequence, ARingIsAndAShortSceneIsNot) {
  std::string why;
  EXPECT_TRUE(LooksLikeVideoSequence(VideoRing(200, 100, 20).tracks, &why)) << why;
  EXPECT_THAT(why, HasSubstr("200 frames"));
  // 30 frames, each track seen in 30 % of them: neither long nor short-lived.
  RingSceneOptions short_ring;
  short_ring.num_frames = 30;
  short_ring.num_tracks = 600;
  short_ring.visible_fraction = 0.3;
  EXPECT_FALSE(LooksLikeVideoSequence(MakeRingScene(short_ring, 1).tracks, &why)) << why;
}

TEST(SequentialInitialization, ReachesTheBasinOfTheOptimumOnALoop) {
  const SyntheticScene scene = VideoRing(240, 100, 20);
  Cameras cameras;
  Points4 points;
  const SequentialInitializationSummary s =
      RunSequentialInitialization(SequentialInitializationOptions(), scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.segment_frames, 20);
  EXPECT_EQ(s.segments, 12);
  EXPECT_EQ(s.merges, 11);
  EXPECT_EQ(s.failed_tracks, 0);
  ASSERT_EQ(cameras.size(), 240u);
  // The segments adjusted, the merges registered only: the start is close,
  // and bundle adjustment as Reconstruct runs it after this initialization
  // (a coarse space per segment, the sequence's tolerance) finishes it in a
  // few iterations.
  const double start = ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px;
  EXPECT_LT(start, 1.0);
  BundleAdjustmentOptions options;
  options.coarse_segment_frames = s.segment_frames;
  options.function_tolerance = ReconstructionOptions().sequence_function_tolerance;
  BundleAdjustmentSummary b = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(b.IsSolutionUsable()) << b.message;
  EXPECT_LT(b.final_normalized_cost_px, 1.002 * Optimum(scene));
  EXPECT_LE(b.iterations, 15);
}

// Frames [begin, end) of `scene`, renumbered from 0, the tracks seen there
// at least twice.
Tracks Stretch(const SyntheticScene& scene, FrameIndex begin, FrameIndex end) {
  std::vector<Observation> kept;
  std::vector<int> seen(static_cast<std::size_t>(scene.tracks.num_tracks()), 0);
  for (Observation o : scene.tracks.observations()) {
    if (o.frame < begin || o.frame >= end) continue;
    o.frame -= begin;
    kept.push_back(o);
    ++seen[o.track];
  }
  std::vector<Observation> twice;
  for (const Observation& o : kept) {
    if (seen[o.track] >= 2) twice.push_back(o);
  }
  return Tracks(end - begin, scene.tracks.num_tracks(), std::move(twice));
}

TEST(SequentialInitialization, ReconstructsALeafAgainWhenItsAdjustmentDoesNotConverge) {
  // 80 frames of the 1000-frame ring. With seed 1 the cheap start of its
  // second leaf (the ring's frames 100-119) grows from frames 17 and 19 at
  // the leaf's end, by resection alone, and lands at 110 px; its 8
  // iterations of bundle adjustment end near 1 px, not converged.
  const SyntheticScene ring = VideoRing(1000, 1000, 20);
  const Tracks tracks = Stretch(ring, 80, 160);
  SequentialInitializationOptions options;
  options.segment_frames = 20;
  // The same cheap start again: what the leaves give without a real retry.
  SequentialInitializationOptions cheap = options;
  cheap.segment_retry = cheap.segment;
  Cameras cameras, cheap_cameras;
  Points4 points, cheap_points;
  const SequentialInitializationSummary s =
      RunSequentialInitialization(options, tracks, &cameras, &points);
  const SequentialInitializationSummary c =
      RunSequentialInitialization(cheap, tracks, &cheap_cameras, &cheap_points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_TRUE(c.IsSolutionUsable()) << c.message;
  EXPECT_GE(s.retried_segments, 1);
  const double start = ReprojectionStats(tracks, cameras, points).normalized_cost_px;
  const double cheap_start = ReprojectionStats(tracks, cheap_cameras, cheap_points).normalized_cost_px;
  // The noise is 0.5 px: with the full incremental initialization for the
  // leaf that did not converge, the start is at the noise; without, well above.
  EXPECT_LT(start, 0.55);
  EXPECT_GT(cheap_start, 0.6);
}

TEST(SequentialInitialization, TheSameForAnyNumberOfThreads) {
  const SyntheticScene scene = VideoRing(160, 100, 20);
  SequentialInitializationOptions one, two;
  two.num_threads = 2;
  Cameras c1, c2;
  Points4 p1, p2;
  ASSERT_TRUE(RunSequentialInitialization(one, scene.tracks, &c1, &p1).IsSolutionUsable());
  ASSERT_TRUE(RunSequentialInitialization(two, scene.tracks, &c2, &p2).IsSolutionUsable());
  for (std::size_t f = 0; f < c1.size(); ++f) EXPECT_EQ(c1[f], c2[f]) << "frame " << f;
  ASSERT_EQ(p1.cols(), p2.cols());
  EXPECT_TRUE((p1.array() == p2.array() || (p1.array().isNaN() && p2.array().isNaN())).all());
}

TEST(SequentialInitialization, NamesTheFramesWhereTheSequenceIsDisconnected) {
  // Two rings one after the other, sharing no track: the merge of the blocks
  // on either side of frame 120 has nothing to register with.
  const Tracks both = TwoRingsSharingNoTrack(120);
  Cameras cameras;
  Points4 points;
  const SequentialInitializationSummary s =
      RunSequentialInitialization(SequentialInitializationOptions(), both, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("share no track"));
}

TEST(Reconstruct, DoesNotFallBackToTheIncrementalInitializationOnALongSequence) {
  // 420 frames in two rings that share no track: the sequential route fails
  // at their seam, and auto does not start the O(p · F) incremental route on
  // that many frames (it would take hours on 10 000); it says why and how.
  const Tracks both = TwoRingsSharingNoTrack(210);
  Reconstruction result;
  const ReconstructionSummary s = Reconstruct(ReconstructionOptions(), both, &result);
  EXPECT_FALSE(s.success);
  EXPECT_THAT(s.message, HasSubstr("share no track"));
  EXPECT_THAT(s.message, HasSubstr("not tried as a fallback on 420 frames"));
  EXPECT_THAT(s.message, HasSubstr("--init incremental"));
}

TEST(SequentialInitialization, NamesTheSegmentsWithoutParallax) {
  // A 240-frame ring whose frames 100-119 all see from frame 100's camera
  // (noise only between them): that leaf has no pair with parallax. The
  // sequence still reconstructs, and the warning names the leaf and the
  // remedy.
  const SyntheticScene scene = VideoRing(240, 100, 20);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::mt19937_64 rng(7);
  std::vector<Observation> obs;
  for (Observation o : scene.tracks.observations()) {
    if (o.frame >= 100 && o.frame < 120) {
      const Vec3 x = scene.cameras[100] * scene.points.col(o.track).homogeneous();
      o.x = x.x() / x.z() + noise(rng);
      o.y = x.y() / x.z() + noise(rng);
    }
    obs.push_back(o);
  }
  const Tracks still(240, scene.tracks.num_tracks(), std::move(obs));
  Cameras cameras;
  Points4 points;
  const SequentialInitializationSummary s =
      RunSequentialInitialization(SequentialInitializationOptions(), still, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  std::string codes;
  for (const Warning& w : s.warnings) codes += w.code + ": " + w.message + "\n";
  bool named = false;
  for (const Warning& w : s.warnings) {
    if (w.code != "small_baseline") continue;
    named = true;
    EXPECT_THAT(w.message, HasSubstr("100-119"));
    EXPECT_THAT(w.message, HasSubstr("--segment-frames"));
  }
  EXPECT_TRUE(named) << codes;
}

TEST(Reconstruct, AutoTakesTheSequentialRouteOnAVideoRingAndReachesTheOptimum) {
  const SyntheticScene scene = VideoRing(300, 100, 20);
  Reconstruction result;
  const ReconstructionSummary s = Reconstruct(ReconstructionOptions(), scene.tracks, &result);
  ASSERT_TRUE(s.success) << s.message;
  EXPECT_THAT(s.route, HasSubstr("sequential initialization"));
  EXPECT_THAT(s.route, HasSubstr("the bilinear method is skipped"));
  ASSERT_EQ(s.stages.size(), 2u);
  EXPECT_EQ(s.stages[0].method, "sequential");
  EXPECT_LT(s.final_stats.normalized_cost_px, 1.002 * Optimum(scene));
  for (const Warning& w : s.warnings) {
    EXPECT_NE(w.code, "planar_scene") << w.message;
    EXPECT_NE(w.code, "low_parallax") << w.message;
  }
}

TEST(RepairNonFinite, ResectsCamerasAndTriangulatesPointsAgain) {
  const SyntheticScene scene = VideoRing(60, 100, 20, 0.0);
  Cameras cameras = scene.cameras;
  Points4 points(4, scene.points.cols());
  points.topRows<3>() = scene.points;
  points.row(3).setOnes();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cameras[7].setConstant(nan);
  cameras[31](1, 2) = nan;
  for (TrackIndex t = 0; t < 40; ++t) points.col(3 * t).setConstant(nan);
  const RepairSummary r = RepairNonFinite(scene.tracks, &cameras, &points);
  EXPECT_EQ(r.cameras_resected, 2);
  EXPECT_EQ(r.points_triangulated, 40);
  EXPECT_EQ(r.cameras_left + r.points_left, 0);
  EXPECT_THAT(r.Describe(scene.tracks), HasSubstr("frames 7, 31"));
  EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).max_px, 1e-6);
}

TEST(RepairNonFinite, ABrokenCameraInAnInitializationStillReachesTheOptimum) {
  // One camera and one point of a good start made NaN (a failed resection):
  // bundle adjustment refuses such a start, so Reconstruct repairs it first.
  const SyntheticScene scene = VideoRing(160, 100, 20);
  Cameras cameras;
  Points4 points;
  ASSERT_TRUE(RunSequentialInitialization(SequentialInitializationOptions(), scene.tracks, &cameras,
                                          &points)
                  .IsSolutionUsable());
  cameras[42].setConstant(std::numeric_limits<double>::quiet_NaN());
  points.col(5).setConstant(std::numeric_limits<double>::quiet_NaN());
  const RepairSummary r = RepairNonFinite(scene.tracks, &cameras, &points);
  EXPECT_EQ(r.cameras_resected, 1);
  EXPECT_EQ(r.points_triangulated, 1);
  BundleAdjustmentOptions options;  // as Reconstruct runs it after this initialization
  options.coarse_segment_frames = 20;
  options.function_tolerance = ReconstructionOptions().sequence_function_tolerance;
  const BundleAdjustmentSummary b = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(b.IsSolutionUsable()) << b.message;
  EXPECT_LT(b.final_normalized_cost_px, 1.002 * Optimum(scene));
}

}  // namespace
}  // namespace psfm
