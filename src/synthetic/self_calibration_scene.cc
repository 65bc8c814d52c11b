// The self-calibration scene (synthetic/scenes.h): cameras that satisfy the
// priors of the metric upgrade, in general or turntable motion.
#include <cmath>

#include "psfm/core/check.h"
#include "psfm/synthetic/scenes.h"
#include "scene_building.h"
#include "scene_random.h"

namespace psfm {

using synthetic_internal::OptionCheck;
using synthetic_internal::SceneRandom;
using synthetic_internal::Stream;

bool SelfCalibrationSceneOptions::Check(std::string* why) const {
  OptionCheck check(why);
  check.Require(motion == Motion::kGeneral || motion == Motion::kTurntable, "unknown motion")
      .Require(num_frames >= 2, "num_frames must be >= 2")
      .Require(num_points >= 8, "num_points must be >= 8")
      .Require(std::isfinite(sphere_radius) && sphere_radius > 0, "sphere_radius must be > 0")
      .Require(std::isfinite(camera_distance) && camera_distance > sphere_radius,
               "camera_distance must exceed sphere_radius")
      .Require(std::isfinite(cap_angle_deg) && cap_angle_deg >= 0 && cap_angle_deg <= 360,
               "cap_angle_deg must be in [0, 360]")
      .Require(std::isfinite(target_jitter) && target_jitter >= 0, "target_jitter must be >= 0")
      .Require(std::isfinite(roll_deg) && roll_deg >= 0, "roll_deg must be >= 0")
      .Require(std::isfinite(turntable_step_deg), "turntable_step_deg must be finite")
      .Require(std::isfinite(elevation_deg) && std::abs(elevation_deg) < 80,
               "elevation_deg must be in (-80, 80)")
      .Require(image_width > 0 && image_height > 0, "the image size must be > 0")
      .Require(std::isfinite(focal_px) && focal_px > 0, "focal_px must be > 0")
      .Require(std::isfinite(focal_variation) && focal_variation >= 0 && focal_variation < 1,
               "focal_variation must be in [0, 1)")
      .Require(std::isfinite(noise_px) && noise_px >= 0, "noise_px must be >= 0");
  return check.ok();
}

SyntheticScene MakeSelfCalibrationScene(const SelfCalibrationSceneOptions& options,
                                        std::uint64_t seed) {
  CheckOptions(__func__, options);
  SceneRandom geometry(seed, Stream::kGeometry);
  SceneRandom noise(seed, Stream::kNoise);
  constexpr double kDeg = SceneRandom::kPi / 180.0;
  SyntheticScene scene =
      synthetic_internal::SceneWithPointsInBall(options.image_width, options.image_height,
                                                options.noise_px, options.num_points,
                                                options.sphere_radius, &geometry);
  for (int i = 0; i < options.num_frames; ++i) {
    const double f = options.focal_px * (1.0 + geometry.Uniform(-1, 1) * options.focal_variation);
    Mat3 K = Mat3::Identity();
    K(0, 0) = K(1, 1) = f;
    K(0, 2) = (options.image_width - 1) / 2.0;
    K(1, 2) = (options.image_height - 1) / 2.0;
    Vec3 centre, target = Vec3::Zero(), down(0, 0, -1);
    double roll = 0;
    if (options.motion == SelfCalibrationSceneOptions::Motion::kGeneral) {
      // Uniform on the cap of half-angle cap_angle_deg / 2 about +z.
      const double half = 0.5 * options.cap_angle_deg * kDeg;
      const double z = geometry.Uniform(std::cos(half), 1.0);
      const double phi = geometry.Uniform(0, 2 * SceneRandom::kPi);
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      centre = options.camera_distance * Vec3(r * std::cos(phi), r * std::sin(phi), z);
      target = geometry.InBall(options.target_jitter);
      down = Vec3(0, 1, 0);
      roll = geometry.Uniform(-1, 1) * options.roll_deg * kDeg;
    } else {
      const double angle = i * options.turntable_step_deg * kDeg;
      const double el = options.elevation_deg * kDeg;
      centre = options.camera_distance *
               Vec3(std::cos(el) * std::cos(angle), std::cos(el) * std::sin(angle), std::sin(el));
    }
    scene.intrinsics.push_back(K);
    scene.cameras.push_back(synthetic_internal::LookAtCamera(K, centre, target, down, roll));
  }
  scene.tracks = synthetic_internal::ObserveAll(scene.cameras, scene.points, options.noise_px,
                                                std::max(options.image_width, options.image_height),
                                                &noise);
  std::vector<FrameInfo> infos = scene.tracks.frame_infos();
  for (FrameInfo& info : infos) {
    info.width = options.image_width;
    info.height = options.image_height;
  }
  scene.tracks.set_frame_infos(std::move(infos));
  return scene;
}

}  // namespace psfm
