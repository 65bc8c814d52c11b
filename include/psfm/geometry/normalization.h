// Hartley's conditioning (Hartley 1995; Mahamud et al. 2001, §5): translate
// points to their centroid and scale them isotropically so that their mean
// distance from the origin is √2 (image points) or √3 (3D points). Linear
// estimators work on conditioned coordinates and undo the transform on the
// result, which makes them invariant to the pixel origin and scale.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// T with T [x; 1] conditioned. No points: identity. All points coincident (or a
// spread too small to invert): translation only. Never NaN for finite input.
Mat3 HartleyTransform2D(const std::vector<Vec2>& points);
Mat4 HartleyTransform3D(const std::vector<Vec3>& points);

// Conditioning in P^3 that needs no finite point (the points of a projective
// reconstruction can lie on or near its plane at infinity, where dividing by w
// blows up): each point is scaled to unit norm, and T whitens the stacked
// points (T = S^-1 V^T from their SVD U S V^T), so that the conditioned points
// T P_j / |P_j| have an identity second-moment matrix. Any two whitening
// transforms differ by a rotation of R^4, which the DLT solutions do not see;
// for finite points close together the result is, up to such a rotation,
// Hartley's centring and (anisotropic) scaling. *spread (if given) receives
// σ4/σ1 of the stacked unit points: ~0 when the points are coplanar (or fewer
// than 4); the smallest singular values are then clamped to 1e-12 σ1 to keep T
// finite, and callers should refuse the configuration. Points that are zero or
// not finite are ignored.
Mat4 ProjectiveConditioning3D(const std::vector<Vec4>& points, double* spread = nullptr);

// The same for points that must span space: Failed, "<what> are coplanar
// (spread s), <undetermined> is not determined", when the spread is below
// `tolerance`.
Result<Mat4> SpanningConditioning3D(const std::vector<Vec4>& points, double tolerance,
                                    const std::string& what, const std::string& undetermined);

// One Hartley transform per frame of a set of tracks.
class HartleyNormalization {
 public:
  HartleyNormalization() = default;
  static HartleyNormalization Compute(const Tracks& tracks);

  int num_frames() const { return static_cast<int>(transforms_.size()); }
  // normalized = T [x y 1]^T.
  const Mat3& transform(FrameIndex f) const { return transforms_[f]; }
  // T^{-1}, built exactly from the scale and translation (not by inversion).
  const Mat3& inverse_transform(FrameIndex f) const { return inverses_[f]; }

  Vec2 NormalizePoint(FrameIndex f, const Vec2& pixels) const;
  Vec2 DenormalizePoint(FrameIndex f, const Vec2& normalized) const;

  // The same tracks (labels and frame infos included) in conditioned
  // coordinates; `tracks` must have num_frames() frames.
  Tracks Apply(const Tracks& tracks) const;

  // A camera of conditioned coordinates to pixels: T^{-1} M.
  Mat34 DenormalizeCamera(FrameIndex f, const Mat34& M_normalized) const;
  Cameras DenormalizeCameras(const Cameras& normalized) const;
  // A camera of pixels to conditioned coordinates: T M.
  Mat34 NormalizeCamera(FrameIndex f, const Mat34& M_pixels) const;
  Cameras NormalizeCameras(const Cameras& pixels) const;

 private:
  std::vector<Mat3> transforms_;
  std::vector<Mat3> inverses_;
};

}  // namespace psfm
