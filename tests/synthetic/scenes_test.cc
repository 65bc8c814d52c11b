#include "psfm/synthetic/scenes.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "support/test_support.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool SameTracks(const Tracks& a, const Tracks& b) {
  if (a.num_frames() != b.num_frames() || a.num_tracks() != b.num_tracks() ||
      a.num_observations() != b.num_observations()) {
    return false;
  }
  for (std::int64_t k = 0; k < a.num_observations(); ++k) {
    const Observation &p = a.observation(k), &q = b.observation(k);
    if (p.x != q.x || p.y != q.y || p.frame != q.frame || p.track != q.track) return false;
  }
  return true;
}

bool SameCameras(const Cameras& a, const Cameras& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return false;
  return true;
}

bool SameScene(const SyntheticScene& a, const SyntheticScene& b) {
  return SameTracks(a.tracks, b.tracks) && SameTracks(a.test_tracks, b.test_tracks) &&
         SameCameras(a.cameras, b.cameras) && SameCameras(a.test_cameras, b.test_cameras) &&
         a.points == b.points && a.outliers == b.outliers;
}

// Largest distance between an observation and the noise-free projection.
double MaxDeviation(const Tracks& tracks, const Cameras& cameras, const Points3& points) {
  double worst = 0.0;
  for (const Observation& o : tracks.observations()) {
    const Vec2 x = Project(cameras[o.frame], Vec3(points.col(o.track)));
    worst = std::max(worst, (x - Vec2(o.x, o.y)).norm());
  }
  return worst;
}

// The per-coordinate standard deviation of observation - projection.
double NoiseSigma(const Tracks& tracks, const Cameras& cameras, const Points3& points) {
  double sum = 0.0;
  for (const Observation& o : tracks.observations()) {
    const Vec2 x = Project(cameras[o.frame], Vec3(points.col(o.track)));
    sum += (x - Vec2(o.x, o.y)).squaredNorm();
  }
  return std::sqrt(sum / (2.0 * tracks.num_observations()));
}

// The camera looks at `target` when it projects it to the principal point.
void ExpectLooksAt(const Mat34& M, const Vec3& target, double cx, double cy) {
  const Vec2 p = Project(M, target);
  EXPECT_NEAR(p.x(), cx, 1e-9);
  EXPECT_NEAR(p.y(), cy, 1e-9);
  EXPECT_GT(ProjectiveDepth(M, Homogeneous(target)), 0.0);
}

// ---- Mahamud -----------------------------------------------------------------

TEST(MahamudScene, HasThePapersGeometry) {
  const MahamudSceneOptions options;
  const SyntheticScene scene = MakeMahamudScene(options, 1);
  ASSERT_EQ(scene.tracks.num_frames(), 10);
  ASSERT_EQ(scene.tracks.num_tracks(), 30);
  EXPECT_TRUE(scene.tracks.complete());
  ASSERT_EQ(scene.test_tracks.num_frames(), 10);
  EXPECT_TRUE(scene.test_tracks.complete());
  ASSERT_EQ(scene.cameras.size(), 10u);
  ASSERT_EQ(scene.test_cameras.size(), 10u);
  ASSERT_EQ(scene.intrinsics.size(), 10u);
  EXPECT_EQ(scene.image_width, 512);
  EXPECT_EQ(scene.noise_px, 1.0);
  EXPECT_EQ(scene.tracks.frame_info(3).width, 512);
  for (Eigen::Index j = 0; j < scene.points.cols(); ++j) EXPECT_LE(scene.points.col(j).norm(), 100.0);
  EXPECT_EQ(scene.intrinsics[0](0, 0), 256.0);
  EXPECT_EQ(scene.intrinsics[0](0, 2), 256.0);
  // Training centres on the cap: distance 150, within 15° (half of 30°) of its axis.
  for (const Mat34& M : scene.cameras) {
    const Vec3 C = Dehomogenize(CameraCenter(M));
    EXPECT_NEAR(C.norm(), 150.0, 1e-9);
    EXPECT_LE(std::acos(C.z() / C.norm()), 15.0 * kPi / 180.0 + 1e-12);
    ExpectLooksAt(M, Vec3::Zero(), 256, 256);
  }
  double widest = 0.0;  // test views come from all over the sphere
  for (const Mat34& M : scene.test_cameras) {
    const Vec3 C = Dehomogenize(CameraCenter(M));
    EXPECT_NEAR(C.norm(), 150.0, 1e-9);
    widest = std::max(widest, std::acos(C.z() / C.norm()));
    ExpectLooksAt(M, Vec3::Zero(), 256, 256);
  }
  EXPECT_GT(widest, 30.0 * kPi / 180.0);
}

TEST(MahamudScene, NoiseFreeObservationsAreTheProjectionsInsideTheImage) {
  MahamudSceneOptions options;
  options.noise_px = 0.0;
  const SyntheticScene scene = MakeMahamudScene(options, 2);
  EXPECT_LT(MaxDeviation(scene.tracks, scene.cameras, scene.points), 1e-9);
  EXPECT_LT(MaxDeviation(scene.test_tracks, scene.test_cameras, scene.points), 1e-9);
  for (const Tracks* t : {&scene.tracks, &scene.test_tracks}) {
    for (const Observation& o : t->observations()) {
      EXPECT_TRUE(o.x >= 0 && o.x <= 512 && o.y >= 0 && o.y <= 512) << o.x << ", " << o.y;
    }
  }
}

TEST(MahamudScene, NoiseHasTheRequestedSigmaEverywhereAndLeavesTheGeometry) {
  MahamudSceneOptions options;
  options.num_points = 300;
  options.noise_px = 2.0;
  const SyntheticScene noisy = MakeMahamudScene(options, 3);
  EXPECT_NEAR(NoiseSigma(noisy.tracks, noisy.cameras, noisy.points), 2.0, 0.1);
  EXPECT_NEAR(NoiseSigma(noisy.test_tracks, noisy.test_cameras, noisy.points), 2.0, 0.1);
  options.noise_px = 0.0;
  const SyntheticScene clean = MakeMahamudScene(options, 3);
  EXPECT_TRUE(SameCameras(clean.cameras, noisy.cameras));
  EXPECT_TRUE(SameCameras(clean.test_cameras, noisy.test_cameras));
  EXPECT_EQ(clean.points, noisy.points);
}

TEST(MahamudScene, IsReproducibleBySeed) {
  const MahamudSceneOptions options;
  EXPECT_TRUE(SameScene(MakeMahamudScene(options, 42), MakeMahamudScene(options, 42)));
  EXPECT_FALSE(SameScene(MakeMahamudScene(options, 42), MakeMahamudScene(options, 43)));
}

TEST(MahamudScene, WithoutTestViews) {
  MahamudSceneOptions options;
  options.num_test_views = 0;
  const SyntheticScene scene = MakeMahamudScene(options, 4);
  EXPECT_TRUE(scene.test_cameras.empty());
  EXPECT_EQ(scene.test_tracks.num_frames(), 0);
}

TEST(MahamudScene, CheckRejectsBadOptions) {
  std::string why;
  EXPECT_TRUE(MahamudSceneOptions().Check(&why));
  MahamudSceneOptions o;
  o.camera_distance = 50;  // inside the ball
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("camera_distance"));
  EXPECT_THROW(MakeMahamudScene(o, 1), UsageError);
  o = MahamudSceneOptions();
  o.noise_px = -1;
  EXPECT_FALSE(o.Check(&why));
  o = MahamudSceneOptions();
  o.cap_angle_deg = 0;
  EXPECT_FALSE(o.Check(&why));
  o = MahamudSceneOptions();
  o.num_points = 0;
  EXPECT_FALSE(o.Check(&why));
  o = MahamudSceneOptions();
  o.focal_px = NAN;
  EXPECT_FALSE(o.Check(&why));
}

// ---- Bartoli -----------------------------------------------------------------

TEST(BartoliScene, HasThePapersGeometry) {
  BartoliSceneOptions options;
  options.num_views = 10;
  const SyntheticScene scene = MakeBartoliScene(options, 5);
  ASSERT_EQ(scene.tracks.num_frames(), 10);
  ASSERT_EQ(scene.tracks.num_tracks(), 50);
  EXPECT_TRUE(scene.tracks.complete());
  EXPECT_TRUE(scene.test_cameras.empty());
  for (Eigen::Index j = 0; j < scene.points.cols(); ++j) EXPECT_LE(scene.points.col(j).norm(), 1.0);
  Vec3 previous = Vec3::Zero();
  for (int i = 0; i < 10; ++i) {
    const Vec3 C = Dehomogenize(CameraCenter(scene.cameras[i]));
    EXPECT_NEAR(C.norm(), 10.0, 1e-9);
    if (i > 0) {
      EXPECT_NEAR((C - previous).norm(), 1.0, 1e-9);
    }
    previous = C;
    ExpectLooksAt(scene.cameras[i], Vec3::Zero(), 500, 500);
    EXPECT_EQ(scene.intrinsics[i](0, 0), 1000.0);
  }
  EXPECT_NEAR(NoiseSigma(scene.tracks, scene.cameras, scene.points), 1.0, 0.15);
}

TEST(BartoliScene, TwoViewsAreSymmetricAboutTheAxis) {
  BartoliSceneOptions options;
  options.noise_px = 0;
  const SyntheticScene scene = MakeBartoliScene(options, 6);
  ASSERT_EQ(scene.cameras.size(), 2u);
  const Vec3 a = Dehomogenize(CameraCenter(scene.cameras[0]));
  const Vec3 b = Dehomogenize(CameraCenter(scene.cameras[1]));
  EXPECT_NEAR((a - b).norm(), 1.0, 1e-12);
  EXPECT_NEAR(a.x(), -b.x(), 1e-12);
  EXPECT_LT(MaxDeviation(scene.tracks, scene.cameras, scene.points), 1e-9);
}

TEST(BartoliScene, IsReproducibleBySeedAndChecksItsOptions) {
  const BartoliSceneOptions options;
  EXPECT_TRUE(SameScene(MakeBartoliScene(options, 8), MakeBartoliScene(options, 8)));
  EXPECT_FALSE(SameScene(MakeBartoliScene(options, 8), MakeBartoliScene(options, 9)));
  std::string why;
  BartoliSceneOptions o;
  o.baseline = 25;  // longer than the circle's diameter
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("baseline"));
  o = BartoliSceneOptions();
  o.num_views = 100;  // 100 cameras 1 m apart on a circle of radius 10 go round it
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THROW(MakeBartoliScene(o, 1), UsageError);
}

// ---- Ring --------------------------------------------------------------------

TEST(RingScene, FramesSeeSlidingWindowsAndTracksAreSeenTwice) {
  const RingSceneOptions options;
  const SyntheticScene scene = MakeRingScene(options, 10);
  const Tracks& t = scene.tracks;
  ASSERT_EQ(t.num_frames(), 50);
  ASSERT_EQ(t.num_tracks(), 1000);
  const int W = options.window();
  ASSERT_EQ(W, 200);
  EXPECT_EQ(t.num_observations(), 50 * 200);
  EXPECT_NEAR(t.missing_fraction(), 0.8, 1e-12);
  for (FrameIndex f = 0; f < t.num_frames(); ++f) {
    ASSERT_EQ(t.frame_size(f), W);
    std::set<TrackIndex> expected;
    for (int k = 0; k < W; ++k) expected.insert((options.window_start(f) + k) % 1000);
    std::set<TrackIndex> seen;
    for (const Observation& o : t.frame_observations(f)) seen.insert(o.track);
    EXPECT_EQ(seen, expected) << "frame " << f;
  }
  for (TrackIndex j = 0; j < t.num_tracks(); ++j) EXPECT_GE(t.track_length(j), 2);
  for (const Mat34& M : scene.cameras) {
    EXPECT_NEAR(Dehomogenize(CameraCenter(M)).norm(), 4.0, 1e-9);
    ExpectLooksAt(M, Vec3::Zero(), 500, 500);
  }
  for (Eigen::Index j = 0; j < scene.points.cols(); ++j) EXPECT_LE(scene.points.col(j).norm(), 1.0);
  EXPECT_NEAR(NoiseSigma(t, scene.cameras, scene.points), 0.5, 0.02);
  EXPECT_TRUE(scene.outliers.empty());
}

TEST(RingScene, FramesFaceTheTracksTheySee) {
  // Tracks are ordered by azimuth and each camera sits at the azimuth of its
  // window's centre: the points it sees are on its side of the ball.
  const RingSceneOptions options;
  const SyntheticScene scene = MakeRingScene(options, 11);
  for (FrameIndex f = 0; f < scene.tracks.num_frames(); ++f) {
    const Vec3 C = Dehomogenize(CameraCenter(scene.cameras[f]));
    for (const Observation& o : scene.tracks.frame_observations(f)) {
      const Vec3 X = scene.points.col(o.track);
      const double azimuth_gap = std::remainder(std::atan2(X.y(), X.x()) - std::atan2(C.y(), C.x()), 2 * kPi);
      EXPECT_LE(std::abs(azimuth_gap), kPi * options.visible_fraction + 2 * kPi / 1000 + 1e-9);
    }
  }
}

// The 5–95 % range of a frame's noise-free x coordinates, the widest over frames.
double WidestFrameSpreadX(const Tracks& tracks) {
  double widest = 0;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    std::vector<double> xs;
    for (const Observation& o : tracks.frame_observations(f)) xs.push_back(o.x);
    std::sort(xs.begin(), xs.end());
    widest = std::max(widest, xs[xs.size() * 19 / 20] - xs[xs.size() / 20]);
  }
  return widest;
}

TEST(RingScene, ATrackerLifetimeSpreadsAFramesPointsOverTheBallWhereTheWedgeNarrows) {
  // 2000 frames, 100 tracks a frame, each seen in 20: the wedge is 3.6° wide,
  // so every frame's points lie within a few pixels of a vertical line; with a
  // tracker's lifetime they cover the ball's image, and the tracks still live
  // in the same 20 or so consecutive frames.
  RingSceneOptions options;
  options.num_frames = 2000;
  options.num_tracks = 2000 * 100 / 20;
  options.visible_fraction = 100.0 / options.num_tracks;
  options.noise_px = 0;
  const SyntheticScene wedge = MakeRingScene(options, 16);
  options.visibility = RingVisibility::kTrackerLifetime;
  const SyntheticScene lifetime = MakeRingScene(options, 16);
  EXPECT_LT(WidestFrameSpreadX(wedge.tracks), 20);
  EXPECT_GT(WidestFrameSpreadX(lifetime.tracks), 200);
  // The same sliding windows: only where the points are differs.
  ASSERT_EQ(lifetime.tracks.num_observations(), wedge.tracks.num_observations());
  for (std::int64_t k = 0; k < wedge.tracks.num_observations(); ++k) {
    ASSERT_EQ(lifetime.tracks.observation(k).frame, wedge.tracks.observation(k).frame);
    ASSERT_EQ(lifetime.tracks.observation(k).track, wedge.tracks.observation(k).track);
  }
  EXPECT_NEAR(MaxDeviation(lifetime.tracks, lifetime.cameras, lifetime.points), 0, 1e-6);
}

TEST(RingScene, OutliersAreExactlyTheRequestedFractionAndDistance) {
  RingSceneOptions options;
  options.outlier_fraction = 0.05;
  options.outlier_px = 40;
  options.noise_px = 0.0;
  const SyntheticScene scene = MakeRingScene(options, 12);
  const std::int64_t p = scene.tracks.num_observations();
  ASSERT_EQ(static_cast<std::int64_t>(scene.outliers.size()), std::llround(0.05 * p));
  EXPECT_TRUE(std::is_sorted(scene.outliers.begin(), scene.outliers.end()));
  std::set<std::pair<FrameIndex, TrackIndex>> outliers(scene.outliers.begin(), scene.outliers.end());
  EXPECT_EQ(outliers.size(), scene.outliers.size());
  for (const Observation& o : scene.tracks.observations()) {
    const double d = (Project(scene.cameras[o.frame], Vec3(scene.points.col(o.track))) - Vec2(o.x, o.y)).norm();
    if (outliers.count({o.frame, o.track})) {
      EXPECT_NEAR(d, 40.0, 1e-9);
    } else {
      EXPECT_LT(d, 1e-9);
    }
  }
  // The outliers leave the inliers' geometry and noise as they were.
  options.outlier_fraction = 0.0;
  const SyntheticScene clean = MakeRingScene(options, 12);
  EXPECT_TRUE(SameCameras(clean.cameras, scene.cameras));
  EXPECT_EQ(clean.points, scene.points);
}

TEST(RingScene, JumpingTracksFollowTheOppositePointForTheLastThirdOfTheirFrames) {
  RingSceneOptions options;
  options.noise_px = 0.0;
  options.jump_fraction = 0.1;
  const SyntheticScene scene = MakeRingScene(options, 12);
  const int N = options.num_tracks;
  const std::set<std::pair<FrameIndex, TrackIndex>> outliers(scene.outliers.begin(),
                                                             scene.outliers.end());
  std::int64_t expected = 0;
  for (TrackIndex j = 0; j < N; ++j) {
    const auto indices = scene.tracks.track_observations(j);
    const std::size_t jumped = j % 10 == 0 ? indices.size() / 3 : 0;
    expected += static_cast<std::int64_t>(jumped);
    for (std::size_t i = 0; i < indices.size(); ++i) {
      const Observation& o = scene.tracks.observation(indices[i]);
      const bool jumps = i >= indices.size() - jumped;
      const TrackIndex followed = jumps ? (j + N / 2) % N : j;
      EXPECT_LT((Project(scene.cameras[o.frame], Vec3(scene.points.col(followed))) - Vec2(o.x, o.y))
                    .norm(),
                1e-9);
      EXPECT_EQ(outliers.count({o.frame, j}), jumps ? 1u : 0u);
    }
  }
  EXPECT_GT(expected, 0);
  EXPECT_EQ(static_cast<std::int64_t>(scene.outliers.size()), expected);
}

TEST(RingScene, IsReproducibleBySeed) {
  RingSceneOptions options;
  options.outlier_fraction = 0.01;
  EXPECT_TRUE(SameScene(MakeRingScene(options, 13), MakeRingScene(options, 13)));
  EXPECT_FALSE(SameScene(MakeRingScene(options, 13), MakeRingScene(options, 14)));
}

TEST(RingScene, CheckRejectsOptionsThatCannotGiveTwoViewsPerTrackOrEightTracksPerFrame) {
  std::string why;
  EXPECT_TRUE(RingSceneOptions().Check(&why));
  RingSceneOptions o;
  o.num_tracks = 30;
  o.visible_fraction = 0.2;  // windows of 6 tracks
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr(">= 8"));
  EXPECT_THROW(MakeRingScene(o, 1), UsageError);
  o = RingSceneOptions();
  o.num_frames = 5;  // windows of 200 tracks, starts 200 apart: one view each
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr(">= 2"));
  o.num_frames = 10;  // starts 100 apart: two views each
  EXPECT_TRUE(o.Check(&why)) << why;
  const SyntheticScene scene = MakeRingScene(o, 1);
  for (TrackIndex j = 0; j < scene.tracks.num_tracks(); ++j) EXPECT_EQ(scene.tracks.track_length(j), 2);
  o = RingSceneOptions();
  o.num_frames = 1;
  EXPECT_FALSE(o.Check(&why));
  o = RingSceneOptions();
  o.ring_radius = 0.5;
  EXPECT_FALSE(o.Check(&why));
  o = RingSceneOptions();
  o.outlier_fraction = 1.5;
  EXPECT_FALSE(o.Check(&why));
  o = RingSceneOptions();
  o.visible_fraction = 0;
  EXPECT_FALSE(o.Check(&why));
}

// The largest size the benchmarks ask for is well formed. How long it takes
// is bench_scale's generate_s column (docs/benchmarks.md), not an assertion here.
TEST(RingScene, TheLargestSizeIsWellFormed) {
  RingSceneOptions options;
  options.num_frames = 200;
  options.num_tracks = 20000;
  options.visible_fraction = 0.2;
  options.outlier_fraction = 0.01;
  const SyntheticScene scene = MakeRingScene(options, 15);
  EXPECT_EQ(scene.tracks.num_observations(), 200 * 4000);
  for (TrackIndex j = 0; j < scene.tracks.num_tracks(); ++j) ASSERT_GE(scene.tracks.track_length(j), 2);
}

}  // namespace
}  // namespace psfm
