#include <algorithm>
#include <cmath>
#include <limits>

#include "psfm/core/check.h"
#include "psfm/synthetic/scenes.h"
#include "scene_building.h"
#include "scene_random.h"

namespace psfm {

using synthetic_internal::OptionCheck;
using synthetic_internal::SceneRandom;
using synthetic_internal::Stream;

namespace {
constexpr int kMinTracksPerFrame = 8;
constexpr int kMinFramesPerTrack = 2;
}  // namespace

int RingSceneOptions::window() const {
  const double w = std::round(visible_fraction * static_cast<double>(num_tracks));
  return static_cast<int>(std::clamp(w, 0.0, static_cast<double>(std::max(num_tracks, 0))));
}

int RingSceneOptions::window_start(FrameIndex f) const {
  return static_cast<int>(static_cast<std::int64_t>(f) * num_tracks / num_frames);
}

bool RingSceneOptions::Check(std::string* why) const {
  OptionCheck check(why);
  check.Require(num_frames >= kMinFramesPerTrack, "num_frames must be >= 2 (tracks need 2 views)")
      .Require(num_tracks >= kMinTracksPerFrame, "num_tracks must be >= 8 (frames need 8 tracks)")
      .Require(std::isfinite(visible_fraction) && visible_fraction > 0 && visible_fraction <= 1,
               "visible_fraction must be in (0, 1]")
      .Require(std::isfinite(noise_px) && noise_px >= 0, "noise_px must be >= 0")
      .Require(std::isfinite(outlier_fraction) && outlier_fraction >= 0 && outlier_fraction <= 1,
               "outlier_fraction must be in [0, 1]")
      .Require(std::isfinite(jump_fraction) && jump_fraction >= 0 && jump_fraction <= 1,
               "jump_fraction must be in [0, 1]")
      .Require(std::isfinite(outlier_px) && outlier_px >= 0, "outlier_px must be >= 0")
      .Require(image_size > 0, "image_size must be > 0")
      .Require(std::isfinite(focal_px) && focal_px > 0, "focal_px must be > 0")
      .Require(std::isfinite(ball_radius) && ball_radius > 0, "ball_radius must be > 0")
      .Require(std::isfinite(ring_radius) && ring_radius > ball_radius,
               "ring_radius must exceed ball_radius (cameras outside the points)")
      .Require(std::isfinite(elevation_jitter_deg) && elevation_jitter_deg >= 0 &&
                   elevation_jitter_deg < 90,
               "elevation_jitter_deg must be in [0, 90)");
  if (!check.ok()) return false;
  const int W = window();
  check.Require(W >= kMinTracksPerFrame,
                "visible_fraction " + std::to_string(visible_fraction) + " of " +
                    std::to_string(num_tracks) + " tracks gives windows of " + std::to_string(W) +
                    " tracks; frames need >= 8")
      .Require(static_cast<std::int64_t>(W) * num_frames < std::numeric_limits<std::int32_t>::max(),
               "more than 2^31 observations");
  if (!check.ok()) return false;
  // Every track must fall in >= 2 windows. The starts are spread evenly, so
  // the least covered tracks are found in one O(frames + tracks) sweep.
  std::vector<int> coverage_change(static_cast<std::size_t>(num_tracks) + 1, 0);
  for (FrameIndex f = 0; f < num_frames; ++f) {
    const int s = window_start(f), e = s + W;  // [s, e), cyclic
    ++coverage_change[s];
    if (e <= num_tracks) {
      --coverage_change[e];
    } else {
      --coverage_change[num_tracks];
      ++coverage_change[0];
      --coverage_change[e - num_tracks];
    }
  }
  int coverage = 0, least = std::numeric_limits<int>::max();
  for (int j = 0; j < num_tracks; ++j) least = std::min(least, coverage += coverage_change[j]);
  check.Require(least >= kMinFramesPerTrack,
                "windows of " + std::to_string(W) + " tracks in " + std::to_string(num_frames) +
                    " frames leave tracks seen in " + std::to_string(least) +
                    " frame(s); raise visible_fraction or num_frames so that each track is seen "
                    "in >= 2");
  return check.ok();
}

SyntheticScene MakeRingScene(const RingSceneOptions& options, std::uint64_t seed) {
  CheckOptions(__func__, options);
  SceneRandom geometry(seed, Stream::kGeometry);
  SceneRandom noise(seed, Stream::kNoise);
  SceneRandom outliers(seed, Stream::kOutliers);
  const double two_pi = 2.0 * SceneRandom::kPi;
  const int F = options.num_frames, N = options.num_tracks, W = options.window();

  SyntheticScene scene;
  scene.image_width = scene.image_height = options.image_size;
  scene.noise_px = options.noise_px;

  // Uniform in the ball; for the wedge, turned about z so that track j's
  // azimuth lies in [j, j + 1) · 2π / N: the rotation keeps the distribution
  // uniform (azimuth is independent of radius and height) and orders the
  // tracks around the ring.
  scene.points.resize(3, N);
  for (TrackIndex j = 0; j < N; ++j) {
    const Vec3 X = geometry.InBall(options.ball_radius);
    if (options.visibility == RingVisibility::kTrackerLifetime) {
      scene.points.col(j) = X;
      continue;
    }
    const double rho = std::hypot(X.x(), X.y());
    const double azimuth = two_pi * (j + geometry.Uniform()) / N;
    scene.points.col(j) = Vec3(rho * std::cos(azimuth), rho * std::sin(azimuth), X.z());
  }

  const Mat3 K = synthetic_internal::Intrinsics(options.focal_px, options.image_size);
  const double jitter = options.elevation_jitter_deg * SceneRandom::kPi / 180.0;
  for (FrameIndex f = 0; f < F; ++f) {
    const double azimuth = two_pi * (options.window_start(f) + 0.5 * W) / N;
    const double elevation = geometry.Uniform(-jitter, jitter);
    const Vec3 centre = options.ring_radius * Vec3(std::cos(elevation) * std::cos(azimuth),
                                                   std::cos(elevation) * std::sin(azimuth),
                                                   std::sin(elevation));
    // Upright: image rows grow along -z.
    scene.cameras.push_back(
        synthetic_internal::LookAtCamera(K, centre, Vec3::Zero(), -Vec3::UnitZ(), 0.0));
    scene.intrinsics.push_back(K);
  }

  // Outliers: exactly round(fraction · p) observations, chosen uniformly by
  // selection sampling (Knuth's algorithm S) in the order of generation.
  const std::int64_t p = static_cast<std::int64_t>(F) * W;
  const std::int64_t num_outliers =
      std::llround(options.outlier_fraction * static_cast<double>(p));
  std::int64_t chosen = 0;
  std::vector<Observation> obs;
  obs.reserve(static_cast<std::size_t>(p));
  for (FrameIndex f = 0; f < F; ++f) {
    const Mat34& M = scene.cameras[f];
    const int start = options.window_start(f);
    for (int k = 0; k < W; ++k) {
      const TrackIndex j = (start + k) % N;
      const Vec3 x = M * scene.points.col(j).homogeneous();
      Vec2 pixel = x.head<2>() / x(2);
      const std::int64_t seen = static_cast<std::int64_t>(f) * W + k;
      const bool outlier = (p - seen) * outliers.Uniform() < (num_outliers - chosen);
      if (outlier) {
        ++chosen;
        const double direction = outliers.Uniform(0.0, two_pi);
        pixel += options.outlier_px * Vec2(std::cos(direction), std::sin(direction));
        scene.outliers.emplace_back(f, j);
      } else {
        pixel += options.noise_px * Vec2(noise.Gaussian(), noise.Gaussian());
      }
      obs.push_back({pixel.x(), pixel.y(), f, j});
    }
  }
  scene.tracks = Tracks(F, N, std::move(obs));
  if (options.jump_fraction > 0) {
    obs.assign(scene.tracks.observations().begin(), scene.tracks.observations().end());
    const int period = std::max(1, static_cast<int>(std::lround(1.0 / options.jump_fraction)));
    for (TrackIndex j = 0; j < N; j += period) {
      const auto indices = scene.tracks.track_observations(j);
      const Vec3 other = scene.points.col((j + N / 2) % N);
      for (std::size_t i = indices.size() - indices.size() / 3; i < indices.size(); ++i) {
        Observation& o = obs[static_cast<std::size_t>(indices[i])];
        const Vec3 x = scene.cameras[o.frame] * other.homogeneous();
        o.x = x(0) / x(2);
        o.y = x(1) / x(2);
        scene.outliers.emplace_back(o.frame, j);
      }
    }
    scene.tracks = Tracks(F, N, std::move(obs));
  }
  std::sort(scene.outliers.begin(), scene.outliers.end());
  scene.outliers.erase(std::unique(scene.outliers.begin(), scene.outliers.end()),
                       scene.outliers.end());
  std::vector<FrameInfo> infos(F);
  for (FrameIndex f = 0; f < F; ++f) {
    infos[f].label = f;
    infos[f].width = infos[f].height = options.image_size;
  }
  scene.tracks.set_frame_infos(std::move(infos));
  return scene;
}

}  // namespace psfm
