// Pieces shared by the scene generators.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/synthetic/scenes.h"
#include "scene_random.h"

namespace psfm::synthetic_internal {

// A scene of image_width x image_height pixels and noise_px, with
// num_points points drawn uniformly in the ball of `radius` about the origin
// (from `geometry`, in order).
SyntheticScene SceneWithPointsInBall(int image_width, int image_height, double noise_px,
                                     int num_points, double radius, SceneRandom* geometry);

// K with focal length f (square pixels, no skew) and the principal point at
// the centre of a size x size image.
Mat3 Intrinsics(double focal_px, int image_size);

// K [R | -R C] for a camera at `centre` whose optical axis points at `target`.
// `down_hint` (not parallel to the axis) fixes the image's downward direction
// (y = row grows along it) before the roll (radians) turns the image about the axis.
Mat34 LookAtCamera(const Mat3& K, const Vec3& centre, const Vec3& target, const Vec3& down_hint,
                   double roll);

// Every point seen in every camera, with gaussian noise of sigma_px (drawn in
// (frame, track) order, x then y).
Tracks ObserveAll(const Cameras& cameras, const Points3& points, double sigma_px, int image_size,
                  SceneRandom* noise);

// Builds Check() messages: the first failed requirement is the one reported.
class OptionCheck {
 public:
  explicit OptionCheck(std::string* why) : why_(why) {}
  // Records `message` if !condition and nothing failed before; returns *this.
  OptionCheck& Require(bool condition, const std::string& message);
  bool ok() const { return ok_; }

 private:
  std::string* why_;
  bool ok_ = true;
};

}  // namespace psfm::synthetic_internal
