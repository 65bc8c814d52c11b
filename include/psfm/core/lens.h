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

#include "psfm/core/types.h"

namespace psfm {

struct RadialDistortion {
  Vec2 centre = Vec2::Zero();  // pixels
  double unit = 1.0;           // pixels per unit of ρ, > 0
  double k1 = 0.0, k2 = 0.0;

  bool IsIdentity() const { return k1 == 0.0 && k2 == 0.0; }
};

}  // namespace psfm
