#include <cmath>
#include <algorithm>

#include "psfm/core/check.h"
#include "psfm/synthetic/scenes.h"
#include "scene_building.h"
#include "scene_random.h"

namespace psfm {

using synthetic_internal::OptionCheck;
using synthetic_internal::SceneRandom;
using synthetic_internal::Stream;

bool MahamudSceneOptions::Check(std::string* why) const {
  OptionCheck check(why);
  check.Require(num_points >= 1, "num_points must be >= 1")
      .Require(num_views >= 1, "num_views must be >= 1")
      .Require(num_test_views >= 0, "num_test_views must be >= 0")
      .Require(std::isfinite(sphere_radius) && sphere_radius > 0, "sphere_radius must be > 0")
      .Require(std::isfinite(camera_distance) && camera_distance > sphere_radius,
               "camera_distance must exceed sphere_radius (cameras outside the points)")
      .Require(std::isfinite(cap_angle_deg) && cap_angle_deg > 0 && cap_angle_deg <= 360,
               "cap_angle_deg must be in (0, 360]")
      .Require(image_size > 0, "image_size must be > 0")
      .Require(std::isfinite(focal_px) && focal_px > 0, "focal_px must be > 0")
      .Require(std::isfinite(noise_px) && noise_px >= 0, "noise_px must be >= 0");
  return check.ok();
}

namespace {

// A camera at `centre` looking at the origin, with a roll uniform in [0, 2π).
Mat34 CameraLookingAtOrigin(const Mat3& K, const Vec3& centre, SceneRandom* random) {
  const Vec3 axis = -centre.normalized();
  // Any hint not parallel to the axis: the random roll makes the choice moot.
  const Vec3 hint = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return synthetic_internal::LookAtCamera(K, centre, Vec3::Zero(), hint,
                                          random->Uniform(0.0, 2.0 * SceneRandom::kPi));
}

}  // namespace

SyntheticScene MakeMahamudScene(const MahamudSceneOptions& options, std::uint64_t seed) {
  CheckOptions(__func__, options);
  SceneRandom geometry(seed, Stream::kGeometry);
  SceneRandom test_geometry(seed, Stream::kTestGeometry);
  SceneRandom noise(seed, Stream::kNoise);
  SceneRandom test_noise(seed, Stream::kTestNoise);

  SyntheticScene scene =
      synthetic_internal::SceneWithPointsInBall(options.image_size, options.image_size,
                                                options.noise_px, options.num_points,
                                                options.sphere_radius, &geometry);

  const Mat3 K = synthetic_internal::Intrinsics(options.focal_px, options.image_size);
  // Uniform on the cap of half-angle α around +z: cos θ uniform in [cos α, 1].
  const double cos_half = std::cos(0.5 * options.cap_angle_deg * SceneRandom::kPi / 180.0);
  for (int i = 0; i < options.num_views; ++i) {
    const double cos_theta = 1.0 - geometry.Uniform() * (1.0 - cos_half);
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    const double phi = geometry.Uniform(0.0, 2.0 * SceneRandom::kPi);
    const Vec3 centre =
        options.camera_distance * Vec3(sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta);
    scene.cameras.push_back(CameraLookingAtOrigin(K, centre, &geometry));
    scene.intrinsics.push_back(K);
  }
  for (int i = 0; i < options.num_test_views; ++i) {
    const Vec3 centre = options.camera_distance * test_geometry.UnitVector();
    scene.test_cameras.push_back(CameraLookingAtOrigin(K, centre, &test_geometry));
    scene.test_intrinsics.push_back(K);
  }
  scene.tracks = synthetic_internal::ObserveAll(scene.cameras, scene.points, options.noise_px,
                                                options.image_size, &noise);
  if (options.num_test_views > 0) {
    scene.test_tracks = synthetic_internal::ObserveAll(scene.test_cameras, scene.points,
                                                       options.noise_px, options.image_size,
                                                       &test_noise);
  }
  return scene;
}

}  // namespace psfm
