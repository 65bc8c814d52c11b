#include "psfm/initialization/blockwise_initialization.h"

#include <algorithm>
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
// them. The camera is 4 ball radii from the centre: strong perspective, which
// the unit-depth (affine) blocks only approximate.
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

TEST(BlockwiseInitialization, RingSceneGivesAModerateStart) {
  for (double noise : {0.0, 0.5}) {
    const SyntheticScene scene = Ring(noise);
    Cameras cameras;
    Points4 points;
    const BlockwiseInitializationSummary s =
        RunBlockwiseInitialization({}, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    EXPECT_EQ(s.termination, Termination::kClosedForm);
    EXPECT_TRUE(s.unregistered_frames.empty());
    EXPECT_EQ(s.failed_tracks, 0);
    EXPECT_EQ(s.triangulated_tracks, 600);
    ASSERT_EQ(cameras.size(), 30u);
    EXPECT_TRUE(AllCamerasFinite(cameras));
    EXPECT_TRUE(points.allFinite());
    EXPECT_EQ(s.registered_blocks, static_cast<int>(s.blocks.size()));
    EXPECT_EQ(s.factorized_frames + s.resected_frames, 30);
    const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
    EXPECT_EQ(stats.invalid, 0);
    // Unit depths are an affine approximation of cameras 4 radii away: the
    // start is moderate, not exact, even without noise.
    EXPECT_LT(stats.normalized_cost_px, 4.5);  // measured 3.503 (noise 0), 3.458 (noise 0.5)
    EXPECT_GT(stats.normalized_cost_px, 1.0);
    EXPECT_LT(stats.max_px, 60.0);              // measured 35.5, 34.3
  }
}

TEST(BlockwiseInitialization, ProjectiveBlocksRecoverNoiseFreeDataExactly) {
  // With the rectangles solved projectively the registration is the only
  // approximation left, and it is exact on noise-free data, both ways.
  const SyntheticScene scene = Ring(0.0);
  for (BlockRegistration registration :
       {BlockRegistration::kReprojection, BlockRegistration::kPointDistance}) {
    BlockwiseInitializationOptions options;
    options.block_projective_iterations = 50;
    options.registration = registration;
    Cameras cameras;
    Points4 points;
    const BlockwiseInitializationSummary s =
        RunBlockwiseInitialization(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    // measured 4.4e-7 both ways (50 iterations of F do not converge fully)
    EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px, 1e-5);
  }
}

TEST(BlockwiseInitialization, BlocksFollowTheSortedTracksAndTheirRectanglesAreComplete) {
  const SyntheticScene scene = Ring(0.5);
  const Tracks& tracks = scene.tracks;
  BlockwiseInitializationOptions options;
  Cameras cameras;
  Points4 points;
  const BlockwiseInitializationSummary s =
      RunBlockwiseInitialization(options, tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_GE(s.blocks.size(), 2u);
  for (std::size_t b = 0; b < s.blocks.size(); ++b) {
    const BlockwiseBlock& block = s.blocks[b];
    EXPECT_EQ(block.num_tracks, options.block_size);
    if (b > 0) {
      EXPECT_LT(s.blocks[b - 1].first_sorted, block.first_sorted);
      // Consecutive blocks overlap by at least `overlap` sorted tracks.
      EXPECT_LE(block.first_sorted, s.blocks[b - 1].first_sorted + options.block_size - options.overlap);
    }
    ASSERT_GE(static_cast<int>(block.rectangle_frames.size()), options.min_frames_per_block);
    ASSERT_GE(static_cast<int>(block.rectangle_tracks.size()), options.min_tracks_per_block);
    for (FrameIndex f : block.rectangle_frames) {
      for (TrackIndex t : block.rectangle_tracks) {
        EXPECT_NE(tracks.Find(f, t), nullptr) << "block " << b << " frame " << f << " track " << t;
      }
    }
    EXPECT_TRUE(block.registered);
    if (static_cast<int>(b) != s.reference_block) {
      EXPECT_GE(block.registration_tracks, options.min_registration_tracks);
      // measured medians 2.0-3.1 px, and 10.3, 13.3 px for the two blocks registered
      // last, where the ring closes and the drift of the affine chain shows
      EXPECT_LT(block.registration_error_px, 20.0);
    }
    EXPECT_LT(block.singular_value_ratio, 0.3);  // measured 0.07–0.11 on this scene
  }
  EXPECT_EQ(s.blocks.back().first_sorted + s.blocks.back().num_tracks, 600);
  ASSERT_GE(s.reference_block, 0);
  EXPECT_EQ(s.blocks[s.reference_block].registration_error_px, 0.0);
}

TEST(BlockwiseInitialization, IsDeterministic) {
  const SyntheticScene scene = Ring(0.5, 3);
  Cameras c1, c2;
  Points4 p1, p2;
  const auto s1 = RunBlockwiseInitialization({}, scene.tracks, &c1, &p1);
  const auto s2 = RunBlockwiseInitialization({}, scene.tracks, &c2, &p2);
  ASSERT_TRUE(s1.IsSolutionUsable() && s2.IsSolutionUsable());
  ASSERT_EQ(c1.size(), c2.size());
  for (std::size_t f = 0; f < c1.size(); ++f) {
    EXPECT_EQ(std::memcmp(c1[f].data(), c2[f].data(), sizeof(double) * 12), 0) << "frame " << f;
  }
  ASSERT_EQ(p1.cols(), p2.cols());
  EXPECT_EQ(std::memcmp(p1.data(), p2.data(), sizeof(double) * p1.size()), 0);
}

TEST(BlockwiseInitialization, FramesNoBlockCoversAreResected) {
  // Blocks too small to span the whole sequence with rectangles of >= 3
  // frames leave some frames to resection; every frame still gets a camera.
  const SyntheticScene scene = Ring(0.5);
  BlockwiseInitializationOptions options;
  options.block_size = 20;
  options.overlap = 10;
  options.min_frames_per_block = 9;
  Cameras cameras;
  Points4 points;
  const BlockwiseInitializationSummary s =
      RunBlockwiseInitialization(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.factorized_frames + s.resected_frames, 30);
  EXPECT_TRUE(AllCamerasFinite(cameras));
  EXPECT_EQ(s.failed_tracks, 0);
  EXPECT_TRUE(std::isfinite(ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px));
}

TEST(BlockwiseInitialization, FrameSharingTooFewTracksIsNamed) {
  const SyntheticScene scene = Ring(0.5);
  std::vector<Observation> obs;
  int kept = 0;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame == 15 && kept++ >= 5) continue;
    obs.push_back(o);
  }
  Cameras cameras;
  Points4 points;
  const BlockwiseInitializationSummary s =
      RunBlockwiseInitialization({}, Tracks(30, 600, std::move(obs)), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.termination, Termination::kFailed);
  EXPECT_THAT(s.message, HasSubstr("frame 15 shares fewer than 6 tracks"));
  EXPECT_EQ(s.unregistered_frames, std::vector<FrameIndex>{15});
}

TEST(BlockwiseInitialization, DisconnectedBlocksFailClearly) {
  const Tracks apart = SideBySide(Ring(0.5, 1, 15, 300).tracks, Ring(0.5, 2, 15, 300).tracks, 0);
  Cameras cameras;
  Points4 points;
  BlockwiseInitializationSummary s = RunBlockwiseInitialization({}, apart, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("2 groups that share no track"));
  EXPECT_THAT(s.message, HasSubstr("frames 15-29 with 300 tracks"));

  // Three bridging tracks: connected, but neither a block registration nor a
  // resection can cross.
  const Tracks bridged = SideBySide(Ring(0.5, 1, 15, 300).tracks, Ring(0.5, 2, 15, 300).tracks, 3);
  s = RunBlockwiseInitialization({}, bridged, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_EQ(s.unregistered_frames.size(), 15u);
  EXPECT_THAT(s.message, HasSubstr("15 of 30 frames could not be reached"));
  EXPECT_THAT(s.message, HasSubstr("blocks could not be registered"));
  EXPECT_THAT(s.message, HasSubstr("disconnected"));
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_EQ(s.warnings.back().code, "unused_blocks");
}

TEST(BlockwiseInitialization, TooFewTracksOrNoRectangleFail) {
  const SyntheticScene scene = Ring(0.5, 1, 10, 40);
  std::vector<Observation> obs;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.track < 9) obs.push_back(o);
  }
  Cameras cameras;
  Points4 points;
  BlockwiseInitializationSummary s =
      RunBlockwiseInitialization({}, Tracks(10, 9, std::move(obs)), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("needs at least 10 tracks"));

  // Every track seen in exactly 2 frames: no rectangle of 3 frames exists.
  std::vector<Observation> pairs;
  TrackIndex t = 0;
  for (FrameIndex f = 0; f + 1 < 8; ++f) {
    for (int k = 0; k < 12; ++k, ++t) {
      pairs.push_back({10.0 * k, 5.0 * f, f, t});
      pairs.push_back({10.0 * k + 1, 5.0 * f + 2, f + 1, t});
    }
  }
  s = RunBlockwiseInitialization({}, Tracks(8, t, std::move(pairs)), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("has a complete rectangle of at least 3 frames x 10 tracks"));
}

TEST(BlockwiseInitialization, StrongPerspectiveIsWarnedAbout) {
  PSFM_REQUIRE_SHARED_DATA("oxford_corridor/corridor.measurements.txt");
  Result<RawTracks> raw =
      io::ReadMatrix(testing::SharedDataPath("oxford_corridor/corridor.measurements.txt"));
  ASSERT_TRUE(raw.ok());
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  ASSERT_TRUE(tracks.ok());
  Cameras cameras;
  Points4 points;
  const BlockwiseInitializationSummary s =
      RunBlockwiseInitialization({}, *tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  bool warned = false;
  for (const Warning& w : s.warnings) warned = warned || w.code == "affine_model";
  EXPECT_TRUE(warned);  // corridor: forward motion, sigma5/sigma4 up to 0.95
}

TEST(BlockwiseInitialization, ZeroBaselineEverywhereFails) {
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
  const auto s = RunBlockwiseInitialization({}, Tracks(6, 50, std::move(obs)), &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("50 of 50 tracks could not be triangulated"));
}

TEST(BlockwiseInitialization, OptionsCheck) {
  std::string why;
  BlockwiseInitializationOptions options;
  EXPECT_TRUE(options.Check(&why));
  options.overlap = options.block_size;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("overlap"));
  Cameras c;
  Points4 p;
  EXPECT_THROW(RunBlockwiseInitialization(options, Ring(0.5).tracks, &c, &p), UsageError);
  options = {};
  options.min_registration_tracks = 4;
  EXPECT_FALSE(options.Check(&why));
  options = {};
  options.max_exhaustive_frames = 21;
  EXPECT_FALSE(options.Check(&why));
  options = {};
  options.min_tracks_per_block = 7;
  EXPECT_FALSE(options.Check(&why));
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

class BlockwiseRealData : public ::testing::TestWithParam<RealSet> {};

TEST_P(BlockwiseRealData, SucceedsNearTheMeasuredCost) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.path);
  Result<RawTracks> raw = io::ReadMatrix(testing::SharedDataPath(set.path));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Cameras cameras;
  Points4 points;
  const BlockwiseInitializationSummary s =
      RunBlockwiseInitialization({}, *tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_TRUE(s.unregistered_frames.empty());
  EXPECT_EQ(s.failed_tracks, 0);
  const ErrorStats stats = ReprojectionStats(*tracks, cameras, points);
  ASSERT_TRUE(stats.valid());
  std::cout << set.path << ": " << s.BriefReport() << "\n";
  EXPECT_NEAR(stats.normalized_cost_px, set.measured, set.tolerance * set.measured);
}

// Measured with the defaults (build-init, Release); the block-wise start is
// several times the best known optima (house 0.441660, corridor 0.272462,
// dinosaur trimmed 1.114493 px) — it is a start, not an estimate.
INSTANTIATE_TEST_SUITE_P(
    Sets, BlockwiseRealData,
    ::testing::Values(
        RealSet{"oxford_house/house.measurements.txt", 1.962207},
        RealSet{"oxford_corridor/corridor.measurements.txt", 2.098206},
        RealSet{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.907780},
        RealSet{"oxford_merton1/merton_1.measurements.txt", 1.889574},
        RealSet{"oxford_library/library.measurements.txt", 2.224815},
        RealSet{"unwrap_mosaic_boy/um_boy.measurements.txt", 15.917323, 1.0}),
    [](const auto& info) {
      std::string name = info.param.path;
      name = name.substr(name.find('/') + 1);
      name = name.substr(0, name.find('.'));
      for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

}  // namespace
}  // namespace psfm
