// Seeded synthetic scenes with ground truth: the test benches of Mahamud et al.
// (2001, §5.1) and Bartoli (2002, §5), and a ring of cameras with missing data
// and outliers at any size. The same options and seed give the same scene
// (bit for bit, given the same libm): draws come from std::mt19937_64, whose
// output the standard fixes, through psfm's own uniform and Box-Muller
// gaussian (not std::*_distribution, which differ between libraries).
// Geometry, noise and outliers are drawn from separate streams of the seed,
// so changing noise_px (or the outlier options) leaves the geometry as it is.
// docs/geometry.md describes each scene and the choices where the papers are vague.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct SyntheticScene {
  Tracks tracks;       // observed training tracks (noise and outliers included)
  Cameras cameras;     // true training cameras, in pixels: K [R | -R C]
  Points3 points;      // true points, 3 x num_tracks
  std::vector<Mat3> intrinsics;       // K of each training camera
  Tracks test_tracks;                 // observed test views, same track indexing
  Cameras test_cameras;               // empty when the scene has no test views
  std::vector<Mat3> test_intrinsics;  // K of each test camera
  int image_width = 0, image_height = 0;
  double noise_px = 0;
  // Observations (frame, track) of `tracks` replaced by gross outliers, sorted.
  std::vector<std::pair<FrameIndex, TrackIndex>> outliers;
};

// The scene seen through real lenses, one per frame (core/lens.h): every
// observation of `tracks` becomes its true projection distorted by the frame's
// lens, plus fresh gaussian noise of noise_px drawn from `seed` (so that the
// noise is noise_px in observed pixels, as a detector's), and each FrameInfo
// records its lens. The cameras and points stay the pinhole truth. Test views
// keep their pinhole observations. Scenes with outliers throw UsageError (their
// observations are not projections).
SyntheticScene WithLenses(SyntheticScene scene, const std::vector<RadialDistortion>& lenses,
                          std::uint64_t seed);

// One lens about the image centre, with the half-diagonal as unit (ρ = 1 at
// the corners), for a width × height image.
RadialDistortion ImageLens(int width, int height, double k1, double k2);

// Mahamud et al. 2001, §5.1: points uniform in a ball, training cameras on a
// spherical cap at camera_distance looking at the ball's centre (random roll),
// test cameras anywhere on the sphere of that radius. Complete data; gaussian
// noise of noise_px on every observation, test views included.
struct MahamudSceneOptions {
  int num_points = 30;
  double sphere_radius = 100;
  int num_views = 10;
  double camera_distance = 150;
  // The angle the patch of camera centres subtends at the origin, in full (the
  // paper's "sustaining an angle of 30° from the origin"): centres lie within
  // cap_angle_deg / 2 of the cap's axis.
  double cap_angle_deg = 30;
  int num_test_views = 10;
  int image_size = 512;
  double focal_px = 256;
  double noise_px = 1.0;
  bool Check(std::string* why) const;
};
SyntheticScene MakeMahamudScene(const MahamudSceneOptions& options, std::uint64_t seed);

// Bartoli 2002, §5: points uniform in a ball of radius 1 (metres), cameras
// camera_distance from its centre looking at it, consecutive centres `baseline`
// apart on a circular arc around the centre (so every camera keeps its
// distance), upright, no roll. Complete data, no test views.
struct BartoliSceneOptions {
  int num_points = 50;
  double sphere_radius = 1.0;
  int num_views = 2;
  double focal_px = 1000;
  double camera_distance = 10;
  double baseline = 1.0;
  double noise_px = 1.0;
  int image_size = 1000;
  bool Check(std::string* why) const;
};
SyntheticScene MakeBartoliScene(const BartoliSceneOptions& options, std::uint64_t seed);

// A ring of cameras around a ball of points, with missing data: frame f sees
// the window of W = round(visible_fraction · num_tracks) consecutive tracks
// (cyclically) starting at floor(f · num_tracks / num_frames), from a camera
// at the azimuth of the window's centre, so that each track is seen in about
// num_frames · visible_fraction consecutive frames. Where the tracks' points
// lie is the visibility below. Check() guarantees every frame sees >= 8
// tracks and every track is seen in >= 2 frames. Generation is
// O(observations + frames + tracks).
enum class RingVisibility {
  // The tracks are ordered by azimuth around the ring's axis: a frame sees the
  // wedge of the ball at its own azimuth, W / num_tracks · 360° wide. A ring
  // of many frames with short tracks makes the wedge a sliver: with 1000
  // tracks a frame, each seen in 20 frames, a frame's points span 179 px
  // across the image at 100 frames, 19 px at 1000 and 1.9 px at 10 000 (5–95 %
  // range, 800 px focal length): nearly a plane through the camera centres.
  kAzimuthWedge,
  // The points lie anywhere in the ball, in no order: a frame sees W of them
  // across the whole ball, and a track ends because the tracker loses it, not
  // because it leaves the view, as in a video. A frame's points span about
  // 295 px in x and 300 px in y at any length.
  kTrackerLifetime,
};

struct RingSceneOptions {
  int num_frames = 50;
  int num_tracks = 1000;
  double visible_fraction = 0.2;
  double noise_px = 0.5;
  // This fraction of the observations (rounded) is replaced by the true
  // projection moved outlier_px in a random direction (no noise on them).
  double outlier_fraction = 0.0;
  double outlier_px = 50;
  // Tracks that jump to another feature (a tracker's wrong link): every
  // round(1 / jump_fraction)-th track, from track 0, follows for the last third
  // of its frames (rounded down) the point num_tracks / 2 tracks away,
  // noise-free. Those observations are outliers too.
  double jump_fraction = 0.0;
  int image_size = 1000;
  double focal_px = 800;
  double ball_radius = 1;
  double ring_radius = 4;
  // Camera centres are at a random elevation within ± this of the ring's plane
  // (all on the sphere of radius ring_radius), so that they are not coplanar.
  double elevation_jitter_deg = 10;
  RingVisibility visibility = RingVisibility::kAzimuthWedge;
  bool Check(std::string* why) const;

  // The window size W and the first track of frame f's window.
  int window() const;
  int window_start(FrameIndex f) const;
};
SyntheticScene MakeRingScene(const RingSceneOptions& options, std::uint64_t seed);

// Cameras that satisfy the priors of self-calibration (metric/self_calibration.h):
// zero skew, square pixels, the principal point at the image centre ((w − 1) / 2,
// (h − 1) / 2); one focal length (focal_px) or, with focal_variation > 0, one per
// frame drawn uniformly in focal_px · [1 − v, 1 + v]. Points uniform in a ball
// of sphere_radius; complete data, gaussian noise of noise_px; frame infos carry
// the image size.
//  kGeneral:   centres drawn on the sphere of camera_distance within
//              cap_angle_deg / 2 of the +z axis, each looking at a point drawn
//              within target_jitter of the centre, with a roll drawn within
//              ± roll_deg: rotations about axes spread in all directions;
//  kTurntable: the points turn on a turntable in front of a still camera: the
//              centres on a horizontal circle (about the z axis) of radius
//              camera_distance · cos(elevation_deg), elevation_deg above the
//              points, turntable_step_deg apart, every camera looking at the
//              centre upright — rotations about one axis, a critical motion.
struct SelfCalibrationSceneOptions {
  enum class Motion { kGeneral, kTurntable };
  Motion motion = Motion::kGeneral;
  int num_frames = 10;
  int num_points = 200;
  double sphere_radius = 1.0;
  double camera_distance = 4.0;
  double cap_angle_deg = 90;
  double target_jitter = 0.2;
  double roll_deg = 30;
  double turntable_step_deg = 10;
  double elevation_deg = 25;
  int image_width = 800;
  int image_height = 600;
  double focal_px = 900;
  double focal_variation = 0.0;
  double noise_px = 1.0;
  bool Check(std::string* why) const;
};
SyntheticScene MakeSelfCalibrationScene(const SelfCalibrationSceneOptions& options,
                                        std::uint64_t seed);

}  // namespace psfm
