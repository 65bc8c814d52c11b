#include "scene_building.h"

#include <cmath>

#include "psfm/core/check.h"

namespace psfm::synthetic_internal {

SyntheticScene SceneWithPointsInBall(int image_width, int image_height, double noise_px,
                                     int num_points, double radius, SceneRandom* geometry) {
  SyntheticScene scene;
  scene.image_width = image_width;
  scene.image_height = image_height;
  scene.noise_px = noise_px;
  scene.points.resize(3, num_points);
  for (int j = 0; j < num_points; ++j) scene.points.col(j) = geometry->InBall(radius);
  return scene;
}

Mat3 Intrinsics(double focal_px, int image_size) {
  Mat3 K = Mat3::Identity();
  K(0, 0) = K(1, 1) = focal_px;
  K(0, 2) = K(1, 2) = 0.5 * image_size;
  return K;
}

Mat34 LookAtCamera(const Mat3& K, const Vec3& centre, const Vec3& target, const Vec3& down_hint,
                   double roll) {
  const Vec3 forward = (target - centre).normalized();
  Vec3 down = down_hint - down_hint.dot(forward) * forward;
  PSFM_CHECK_MSG(down.norm() > 1e-9, "the down hint is parallel to the optical axis");
  down.normalize();
  Vec3 right = down.cross(forward);
  // Turn the image about the optical axis.
  const double c = std::cos(roll), s = std::sin(roll);
  const Vec3 rolled_right = c * right + s * down;
  const Vec3 rolled_down = -s * right + c * down;
  Mat3 R;
  R.row(0) = rolled_right.transpose();  // image x: columns
  R.row(1) = rolled_down.transpose();   // image y: rows, downwards
  R.row(2) = forward.transpose();       // depth
  Mat34 Rt;
  Rt << R, -R * centre;
  return K * Rt;
}

Tracks ObserveAll(const Cameras& cameras, const Points3& points, double sigma_px, int image_size,
                  SceneRandom* noise) {
  const int F = static_cast<int>(cameras.size());
  const int N = static_cast<int>(points.cols());
  std::vector<Observation> obs;
  obs.reserve(static_cast<std::size_t>(F) * N);
  for (FrameIndex f = 0; f < F; ++f) {
    for (TrackIndex j = 0; j < N; ++j) {
      const Vec3 x = cameras[f] * points.col(j).homogeneous();
      const double dx = noise->Gaussian(), dy = noise->Gaussian();
      obs.push_back({x(0) / x(2) + sigma_px * dx, x(1) / x(2) + sigma_px * dy, f, j});
    }
  }
  Tracks tracks(F, N, std::move(obs));
  std::vector<FrameInfo> infos(F);
  for (FrameIndex f = 0; f < F; ++f) {
    infos[f].label = f;
    infos[f].width = infos[f].height = image_size;
  }
  tracks.set_frame_infos(std::move(infos));
  return tracks;
}

OptionCheck& OptionCheck::Require(bool condition, const std::string& message) {
  if (ok_ && !condition) {
    ok_ = false;
    if (why_) *why_ = message;
  }
  return *this;
}

}  // namespace psfm::synthetic_internal
