// The lens of a frame beyond its pinhole camera: radial distortion about a
// known centre (issue "Real lenses"; the model COLMAP's SIMPLE_RADIAL / RADIAL
// and BAL use, with the radius in a unit of the caller's choice instead of the
// focal length, which a projective camera does not have):
//
//   x_d = c + (x_u − c) (1 + k1 ρ² + k2 ρ⁴),   ρ = |x_u − c| / unit,
//
// x_u the pinhole (undistorted) image point, x_d the observed one, both in
// pixels of the tracks. The data type lives in core because frames carry it
// (FrameInfo::lens, from the input); what is computed with it is in
// geometry/radial_distortion.h.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/types.h"

namespace psfm {

class Tracks;  // core/tracks.h, which includes this file for FrameInfo::lens

struct RadialDistortion {
  Vec2 centre = Vec2::Zero();  // pixels
  double unit = 1.0;           // pixels per unit of ρ, > 0
  double k1 = 0.0, k2 = 0.0;

  bool IsIdentity() const { return k1 == 0.0 && k2 == 0.0; }
};

// Which lens parameters a solver estimates when it is given lenses
// (bundle adjustment, the metric upgrade, the turntable):
//   kNone      none: the lenses are held as given;
//   kShared    one (k1, k2) for every frame, started from the first adjusted
//              frame's (one lens, one zoom);
//   kPerFrame  one (k1, k2) per frame;
//   kPerCamera one (k1, k2) per input camera (FrameInfo::camera_id, COLMAP's
//              camera_id; CameraGroups in core/tracks.h), started from its
//              first adjusted frame's: frames of one lens share it.
// The distortion acts after the projection, on the image, so it does not
// touch the 15-dimensional projective gauge: every gauge carries over with
// the lens blocks beside the cameras (docs/distortion.md).
enum class DistortionModel { kNone, kShared, kPerFrame, kPerCamera };
// "none", "shared", "per-frame", "per-camera".
const char* ToString(DistortionModel model);
bool ParseDistortionModel(const std::string& name, DistortionModel* model);
PSFM_ENUM_NAMES(DistortionModel, {DistortionModel::kNone, "none"},
                {DistortionModel::kShared, "shared"}, {DistortionModel::kPerFrame, "per-frame"},
                {DistortionModel::kPerCamera, "per-camera"});
// Per frame, the frame whose (k1, k2) it uses under `model`: 0 for kShared,
// the first frame of its input camera for kPerCamera, itself otherwise.
std::vector<int> LensOwners(const Tracks& tracks, DistortionModel model);

}  // namespace psfm
