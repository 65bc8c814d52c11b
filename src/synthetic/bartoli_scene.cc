#include <cmath>

#include "psfm/core/check.h"
#include "psfm/synthetic/scenes.h"
#include "scene_building.h"
#include "scene_random.h"

namespace psfm {

using synthetic_internal::OptionCheck;
using synthetic_internal::SceneRandom;
using synthetic_internal::Stream;

namespace {
// The angle between consecutive cameras on the arc: chord `baseline` on the
// circle of radius `distance`.
double ArcStep(const BartoliSceneOptions& o) { return 2.0 * std::asin(o.baseline / (2.0 * o.camera_distance)); }
}  // namespace

bool BartoliSceneOptions::Check(std::string* why) const {
  OptionCheck check(why);
  check.Require(num_points >= 1, "num_points must be >= 1")
      .Require(num_views >= 1, "num_views must be >= 1")
      .Require(std::isfinite(sphere_radius) && sphere_radius > 0, "sphere_radius must be > 0")
      .Require(std::isfinite(camera_distance) && camera_distance > sphere_radius,
               "camera_distance must exceed sphere_radius (cameras outside the points)")
      .Require(std::isfinite(baseline) && baseline >= 0 && baseline <= 2 * camera_distance,
               "baseline must be in [0, 2 camera_distance] (a chord of the cameras' circle)")
      .Require(image_size > 0, "image_size must be > 0")
      .Require(std::isfinite(focal_px) && focal_px > 0, "focal_px must be > 0")
      .Require(std::isfinite(noise_px) && noise_px >= 0, "noise_px must be >= 0");
  if (check.ok()) {
    check.Require((num_views - 1) * ArcStep(*this) < 2.0 * SceneRandom::kPi,
                  "num_views cameras baseline apart go more than once around the circle");
  }
  return check.ok();
}

SyntheticScene MakeBartoliScene(const BartoliSceneOptions& options, std::uint64_t seed) {
  CheckOptions(__func__, options);
  SceneRandom geometry(seed, Stream::kGeometry);
  SceneRandom noise(seed, Stream::kNoise);

  SyntheticScene scene =
      synthetic_internal::SceneWithPointsInBall(options.image_size, options.image_size,
                                                options.noise_px, options.num_points,
                                                options.sphere_radius, &geometry);

  // Centres on the circle of radius d in the x-z plane, symmetric about -z;
  // image rows grow along +y (upright cameras, no roll).
  const Mat3 K = synthetic_internal::Intrinsics(options.focal_px, options.image_size);
  const double step = ArcStep(options);
  for (int i = 0; i < options.num_views; ++i) {
    const double angle = (i - 0.5 * (options.num_views - 1)) * step;
    const Vec3 centre = options.camera_distance * Vec3(std::sin(angle), 0.0, -std::cos(angle));
    scene.cameras.push_back(
        synthetic_internal::LookAtCamera(K, centre, Vec3::Zero(), Vec3::UnitY(), 0.0));
    scene.intrinsics.push_back(K);
  }
  scene.tracks = synthetic_internal::ObserveAll(scene.cameras, scene.points, options.noise_px,
                                                options.image_size, &noise);
  return scene;
}

}  // namespace psfm
