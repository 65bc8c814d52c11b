#include "psfm/initialization/incremental_initialization.h"

#include <cmath>
#include <cstring>
#include <iostream>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/track_io.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

// Scene (c): a ring of 30 cameras around 600 points, each frame seeing 30 % of
// them (a window sliding around the ring, so the sequence closes a loop).
SyntheticScene Ring(double noise_px, std::uint64_t seed = 1, int frames = 30, int tracks = 600) {
  RingSceneOptions options;
  options.num_frames = frames;
  options.num_tracks = tracks;
  options.visible_fraction = 0.3;
  options.noise_px = noise_px;
  return MakeRingScene(options, seed);
}

bool AllCamerasFinite(const Cameras& cameras) {
  for (const Mat34& M : cameras) {
    if (!M.allFinite()) return false;
  }
  return true;
}

// Frame 0 repeated as frame 1 (the other frames shifted by one): a sequence
// that starts with a zero baseline. jitter_px adds independent noise to the
// copy (a tracker re-detecting the same image).
Tracks DuplicateFirstFrame(const Tracks& tracks, double jitter_px) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Observation> obs;
  for (const Observation& o : tracks.observations()) {
    Observation shifted = o;
    if (o.frame > 0) ++shifted.frame;
    obs.push_back(shifted);
    if (o.frame == 0) {
      Observation copy = o;
      copy.frame = 1;
      copy.x += jitter_px * noise(testing::Rng());
      copy.y += jitter_px * noise(testing::Rng());
      obs.push_back(copy);
    }
  }
  return Tracks(tracks.num_frames() + 1, tracks.num_tracks(), std::move(obs));
}

// Two independent scenes side by side: frames and tracks of `b` after those
// of `a`; `bridges` tracks of `b` are also observed (at made-up positions) in
// frame 0 of `a`.
Tracks SideBySide(const Tracks& a, const Tracks& b, int bridges) {
  std::vector<Observation> obs(a.observations().begin(), a.observations().end());
  for (const Observation& o : b.observations()) {
    obs.push_back({o.x, o.y, o.frame + a.num_frames(), o.track + a.num_tracks()});
  }
  for (int k = 0; k < bridges; ++k) {
    obs.push_back({100.0 + 10 * k, 200.0 + 7 * k, 0, a.num_tracks() + k});
  }
  return Tracks(a.num_frames() + b.num_frames(), a.num_tracks() + b.num_tracks(), std::move(obs));
}

TEST(IncrementalInitialization, NoiseFreeRingIsReconstructedExactly) {
  const SyntheticScene scene = Ring(0.0);
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.termination, Termination::kClosedForm);
  EXPECT_EQ(s.registered_frames, 30);
  EXPECT_TRUE(s.unregistered_frames.empty());
  EXPECT_EQ(s.failed_tracks, 0);
  EXPECT_EQ(s.triangulated_tracks, 600);
  ASSERT_EQ(cameras.size(), 30u);
  ASSERT_EQ(points.cols(), 600);
  EXPECT_TRUE(AllCamerasFinite(cameras));
  EXPECT_TRUE(points.allFinite());
  ASSERT_EQ(s.registration_order.size(), 30u);
  const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
  EXPECT_EQ(stats.invalid, 0);
  EXPECT_LT(stats.max_px, 1e-8);  // measured 5.7e-13
  ASSERT_EQ(s.history.size(), 1u);
  EXPECT_NEAR(s.history[0].max_error_px, stats.max_px, 1e-12);
  EXPECT_GT(s.pair_parallax_tracks, 0);
}

TEST(IncrementalInitialization, NoisyRingStartsAtTheNoiseLevel) {
  const SyntheticScene scene = Ring(0.5);
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.failed_tracks, 0);
  EXPECT_TRUE(AllCamerasFinite(cameras));
  const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
  // 0.5 px noise: the maximum-likelihood normalized cost is a little below 0.5.
  EXPECT_LT(stats.normalized_cost_px, 0.47);  // measured 0.4531
  EXPECT_GT(stats.normalized_cost_px, 0.40);
  EXPECT_LT(stats.max_px, 3.0);               // measured 1.99
}

TEST(IncrementalInitialization, IsDeterministic) {
  const SyntheticScene scene = Ring(0.5, 3);
  Cameras c1, c2;
  Points4 p1, p2;
  const auto s1 = RunIncrementalInitialization({}, scene.tracks, &c1, &p1);
  const auto s2 = RunIncrementalInitialization({}, scene.tracks, &c2, &p2);
  ASSERT_TRUE(s1.IsSolutionUsable() && s2.IsSolutionUsable());
  EXPECT_EQ(s1.registration_order, s2.registration_order);
  ASSERT_EQ(c1.size(), c2.size());
  for (std::size_t f = 0; f < c1.size(); ++f) {
    EXPECT_EQ(std::memcmp(c1[f].data(), c2[f].data(), sizeof(double) * 12), 0) << "frame " << f;
  }
  ASSERT_EQ(p1.cols(), p2.cols());
  EXPECT_EQ(std::memcmp(p1.data(), p2.data(), sizeof(double) * p1.size()), 0);
}

TEST(IncrementalInitialization, DoesNotStartFromARepeatedFrame) {
  const SyntheticScene scene = Ring(0.5);
  for (double jitter : {0.0, 0.3}) {
    const Tracks tracks = DuplicateFirstFrame(scene.tracks, jitter);
    Cameras cameras;
    Points4 points;
    const IncrementalInitializationSummary s =
        RunIncrementalInitialization({}, tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    // Frames 0 and 1 share every track of frame 0, more than any other pair.
    EXPECT_FALSE(s.first_frame == 0 && s.second_frame == 1) << "jitter " << jitter;
    EXPECT_EQ(s.registered_frames, 31);
    EXPECT_EQ(s.failed_tracks, 0);
    // Both copies get (nearly) the same camera (measured distance 0 and 5.3e-4).
    EXPECT_THAT(cameras[1], testing::EqualsUpToScale(cameras[0], 1e-2));
    // measured 0.4564 and 0.4549
    EXPECT_LT(ReprojectionStats(tracks, cameras, points).normalized_cost_px, 0.47);
  }
}

TEST(IncrementalInitialization, ParallaxScoreExplainsTheChoice) {
  // The pair sharing the most tracks is the repeated one (every track of frame
  // 0); the winner is chosen for its parallax instead, and its score says so.
  const Tracks tracks = DuplicateFirstFrame(Ring(0.5).tracks, 0.3);
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable());
  EXPECT_GE(s.pair_parallax_tracks, s.pair_inliers / 2);  // measured 144 of 160
  EXPECT_GT(s.pair_homography_median_px, 3.0);              // measured 18.6
  EXPECT_GE(s.pairs_evaluated, 2);
}

TEST(IncrementalInitialization, FrameSharingTooFewTracksIsNamed) {
  const SyntheticScene scene = Ring(0.5);
  std::vector<Observation> obs;
  int kept = 0;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame == 15 && kept++ >= 5) continue;  // frame 15 keeps 5 tracks
    obs.push_back(o);
  }
  const Tracks tracks(30, 600, std::move(obs));
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.termination, Termination::kFailed);
  EXPECT_THAT(s.message, HasSubstr("frame 15 shares fewer than 6 tracks"));
  EXPECT_EQ(s.unregistered_frames, std::vector<FrameIndex>{15});
}

TEST(IncrementalInitialization, DisconnectedSequencesFailClearly) {
  const Tracks tracks = SideBySide(Ring(0.5, 1, 15, 300).tracks, Ring(0.5, 2, 15, 300).tracks, 0);
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("2 groups that share no track"));
  EXPECT_THAT(s.message, HasSubstr("frames 0-14 with 300 tracks"));
  EXPECT_THAT(s.message, HasSubstr("frames 15-29 with 300 tracks"));
}

TEST(IncrementalInitialization, NearlyDisconnectedSequencesNameTheUnreachedFrames) {
  // Three tracks bridge the two halves: connected, but no resection can cross.
  const Tracks tracks = SideBySide(Ring(0.5, 1, 15, 300).tracks, Ring(0.5, 2, 15, 300).tracks, 3);
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.unregistered_frames.size(), 15u);
  EXPECT_EQ(s.registered_frames, 15);
  EXPECT_THAT(s.message, HasSubstr("15 of 30 frames could not be reached"));
  EXPECT_THAT(s.message, HasSubstr("they share 3 tracks with the reached frames"));
  EXPECT_THAT(s.message, HasSubstr("disconnected"));
  // What was reached is returned: cameras of the registered half, NaN for the rest.
  ASSERT_EQ(cameras.size(), 30u);
  int finite = 0;
  for (const Mat34& M : cameras) finite += M.allFinite() ? 1 : 0;
  EXPECT_EQ(finite, 15);
}

TEST(IncrementalInitialization, TooFewTracksFail) {
  const SyntheticScene scene = Ring(0.5, 1, 10, 40);
  std::vector<Observation> obs;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.track < 12) obs.push_back(o);
  }
  const Tracks tracks(10, 12, std::move(obs));
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("needs at least 16 tracks"));
  Cameras c2;
  Points4 p2;
  const auto empty = RunIncrementalInitialization({}, Tracks(), &c2, &p2);
  EXPECT_FALSE(empty.IsSolutionUsable());
  EXPECT_THAT(empty.message, HasSubstr("at least 2 frames"));
}

TEST(IncrementalInitialization, GrossOutliersAreKeptOutOfTheCameras) {
  RingSceneOptions options;
  options.num_frames = 30;
  options.num_tracks = 600;
  options.visible_fraction = 0.3;
  options.noise_px = 0.5;
  options.outlier_fraction = 0.05;
  const SyntheticScene scene = MakeRingScene(options, 1);
  IncrementalInitializationOptions init;
  init.growth.outlier_threshold_px = 16.0;
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization(init, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  // Error over the observations that are not outliers.
  const std::vector<double> errors = ReprojectionErrors(scene.tracks, cameras, points);
  double sum = 0.0;
  std::int64_t count = 0;
  std::size_t next = 0;
  for (std::int64_t k = 0; k < scene.tracks.num_observations(); ++k) {
    const Observation& o = scene.tracks.observation(k);
    while (next < scene.outliers.size() &&
           scene.outliers[next] < std::make_pair(o.frame, o.track)) {
      ++next;
    }
    if (next < scene.outliers.size() && scene.outliers[next] == std::make_pair(o.frame, o.track)) {
      continue;
    }
    sum += errors[k] * errors[k];
    ++count;
  }
  EXPECT_LT(std::sqrt(sum / (2.0 * count)), 0.55);  // measured 0.464 (2.89 without the option)
  EXPECT_GT(s.resection_outliers, 0);
}

TEST(IncrementalInitialization, RefineHookSeesEveryAddition) {
  const SyntheticScene scene = Ring(0.5);
  IncrementalInitializationOptions options;
  std::vector<int> registered_counts;
  options.refine = [&](Cameras* cameras, Points4* points, const std::vector<char>& registered) {
    ASSERT_EQ(cameras->size(), 30u);
    ASSERT_EQ(points->cols(), 600);
    int n = 0;
    for (std::size_t f = 0; f < registered.size(); ++f) {
      n += registered[f];
      // Registered frames have cameras (in pixels), the others NaN.
      EXPECT_EQ((*cameras)[f].allFinite(), registered[f] != 0);
    }
    registered_counts.push_back(n);
  };
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  // After the pair, then after each of the 28 other frames.
  ASSERT_EQ(registered_counts.size(), 29u);
  for (std::size_t k = 0; k < registered_counts.size(); ++k) {
    EXPECT_EQ(registered_counts[k], static_cast<int>(k) + 2);
  }
}

TEST(IncrementalInitialization, ZeroBaselineEverywhereFails) {
  // Six copies of one image: no camera geometry can be recovered.
  std::uniform_real_distribution<double> u(0.0, 1000.0);
  std::vector<Vec2> image(50);
  for (Vec2& x : image) x = Vec2(u(testing::Rng()), u(testing::Rng()));
  std::vector<Observation> obs;
  for (FrameIndex f = 0; f < 6; ++f) {
    for (TrackIndex t = 0; t < 50; ++t) obs.push_back({image[t].x(), image[t].y(), f, t});
  }
  Cameras cameras;
  Points4 points;
  const auto s = RunIncrementalInitialization({}, Tracks(6, 50, std::move(obs)), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("gives a fundamental matrix"));
}

TEST(IncrementalInitialization, OptionsCheck) {
  std::string why;
  IncrementalInitializationOptions options;
  EXPECT_TRUE(options.Check(&why));
  options.growth.min_resection_points = 5;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("min_resection_points"));
  Cameras c;
  Points4 p;
  EXPECT_THROW(RunIncrementalInitialization(options, Ring(0.5).tracks, &c, &p), UsageError);
  options = {};
  options.epipolar_threshold_px = 0;
  EXPECT_FALSE(options.Check(&why));
  options = {};
  options.ransac_confidence = 1.0;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THROW(RunIncrementalInitialization({}, Ring(0.5).tracks, nullptr, &p), UsageError);
}

// --- real data: every set with missing data succeeds, with the measured
// normalized cost (pixels) written beside its tolerance.
struct RealSet {
  const char* path;
  double measured;  // normalized cost with the defaults, px
  // Allowed relative deviation: the long non-rigid boy sequence is chaotic
  // (one rounding elsewhere moves the start by several percent).
  double tolerance = 0.05;
};

class IncrementalRealData : public ::testing::TestWithParam<RealSet> {};

TEST_P(IncrementalRealData, SucceedsNearTheMeasuredCost) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.path);
  const std::string path = testing::SharedDataPath(set.path);
  // BAL problems through the generic reader, measurement matrices as such.
  Result<RawTracks> raw = path.find(".bz2") != std::string::npos ? io::ReadRawTracks(path)
                                                                  : io::ReadMatrix(path);
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary s =
      RunIncrementalInitialization({}, *tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.registered_frames, tracks->num_frames());
  EXPECT_EQ(s.failed_tracks, 0);
  const ErrorStats stats = ReprojectionStats(*tracks, cameras, points);
  ASSERT_TRUE(stats.valid());
  std::cout << set.path << ": " << s.BriefReport() << "\n";
  EXPECT_NEAR(stats.normalized_cost_px, set.measured, set.tolerance * set.measured);
}

// Measured with the defaults (build-init, Release). For reference, the best
// known optima of the full pipeline (Hong et al. 2016): house 0.441660,
// corridor 0.272462, dinosaur trimmed 1.114493 px.
INSTANTIATE_TEST_SUITE_P(
    Sets, IncrementalRealData,
    ::testing::Values(
        RealSet{"oxford_house/house.measurements.txt", 0.449185},
        RealSet{"oxford_corridor/corridor.measurements.txt", 0.274417},
        RealSet{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.173395},
        RealSet{"oxford_merton1/merton_1.measurements.txt", 0.118654},
        RealSet{"oxford_library/library.measurements.txt", 0.173257},
        RealSet{"unwrap_mosaic_boy/um_boy.measurements.txt", 1.619706, 0.25}),
    [](const auto& info) {
      std::string name = info.param.path;
      name = name.substr(name.find('/') + 1);
      name = name.substr(0, name.find('.'));
      for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

}  // namespace
}  // namespace psfm
