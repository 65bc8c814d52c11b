// Radial lens distortion (core/lens.h has the model and its data type): the
// distortion, its Jacobians and inverse, where it folds, and the conversion of
// k1, k2 between units of ρ. With unit = f (pixels) and c the principal point,
// k1 and k2 are COLMAP's and BAL's; with unit = the image half-diagonal they
// are independent of the image size and of the zoom (`FocalNormalized`
// converts). Templated on the scalar (double, ceres::Jet) where solvers need it.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <vector>

#include "psfm/core/lens.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// The radial factor 1 + k1 ρ² + k2 ρ⁴ at ρ² = rho2.
template <typename T>
T RadialFactor(const T& k1, const T& k2, const T& rho2) {
  return T(1.0) + rho2 * (k1 + k2 * rho2);
}

// x_d of x_u (pixels). T: double, or ceres::Jet for the parameters k = (k1,
// k2) and the point.
template <typename T>
void DistortPoint(const T k[2], const double centre[2], double unit, const T undistorted[2],
                  T distorted[2]) {
  const T dx = undistorted[0] - T(centre[0]), dy = undistorted[1] - T(centre[1]);
  const T rho2 = (dx * dx + dy * dy) / T(unit * unit);
  const T factor = RadialFactor(k[0], k[1], rho2);
  distorted[0] = T(centre[0]) + dx * factor;
  distorted[1] = T(centre[1]) + dy * factor;
}

inline Vec2 Distort(const RadialDistortion& d, const Vec2& undistorted) {
  const double k[2] = {d.k1, d.k2}, c[2] = {d.centre.x(), d.centre.y()};
  const double u[2] = {undistorted.x(), undistorted.y()};
  double x[2];
  DistortPoint(k, c, d.unit, u, x);
  return Vec2(x[0], x[1]);
}

// The Jacobians of Distort at x_u: with respect to the point (2 × 2) and to
// (k1, k2) (2 × 2); either may be null.
void DistortJacobians(const RadialDistortion& d, const Vec2& undistorted, Eigen::Matrix2d* d_point,
                      Eigen::Matrix2d* d_k);

// The radius (in units of ρ) up to which the radial map ρ ↦ ρ (1 + k1 ρ² +
// k2 ρ⁴) increases, that is where 1 + 3 k1 ρ² + 5 k2 ρ⁴ > 0; infinite when
// it increases everywhere. Beyond it the distortion folds the image onto
// itself and has no inverse.
double MonotoneRadius(double k1, double k2);

// The undistorted radius r with r (1 + k1 r² + k2 r⁴) = distorted (both in
// units of ρ), by Newton's method from r = distorted; false when there is
// none below MonotoneRadius (the fold) or the input is not finite.
bool UndistortRadius(double distorted, double k1, double k2, double* radius);

// x_u of x_d; false where UndistortRadius fails.
bool Undistort(const RadialDistortion& d, const Vec2& distorted, Vec2* undistorted);

// k1, k2 for ρ in units of `focal` pixels (COLMAP's and BAL's convention)
// from those of `d` (units of d.unit), and back: k1 scales with the unit's
// square, k2 with its fourth power.
void ToFocalNormalized(const RadialDistortion& d, double focal, double* k1, double* k2);
RadialDistortion FromFocalNormalized(double k1, double k2, double focal, const Vec2& centre,
                                     double unit);

// The tracks with every observation of frame f undistorted by lenses[f]
// (empty: the tracks as they are), pinhole tracks: their FrameInfo::lens is
// cleared. Failed, naming the frame and track, where an observation lies
// beyond its lens's fold (no inverse).
Result<Tracks> UndistortTracks(const Tracks& tracks, const std::vector<RadialDistortion>& lenses);

// The tracks undistorted by the lenses their input described (FrameInfo::lens;
// BAL's), for code that runs psfm's stages on them directly; the tracks as
// they are when no frame has a lens.
Result<Tracks> UndistortByTheirLenses(const Tracks& tracks);

// A frame whose observations cannot determine its lens: fewer than
// kMinLensObservations, or 90 % of them within kMinLensRadius (in units of ρ)
// of the centre, where even k1 = 0.1 moves a point by little more than the
// noise (0.1 · 0.15³ half-diagonals: 0.24 px on a 1000 px image).
inline constexpr int kMinLensObservations = 30;
inline constexpr double kMinLensRadius = 0.15;
struct UndeterminedLens {
  FrameIndex frame = 0;
  std::string why;  // "12 observations", "points within ρ 0.08 of the centre"
};
std::vector<UndeterminedLens> UndeterminedLenses(const Tracks& observed,
                                                 const std::vector<RadialDistortion>& lenses);

// The frames whose lens folds the image where it was observed: the largest
// distorted radius the radial map reaches (at MonotoneRadius) is within that
// of the frame's farthest observation, which the lens then cannot have seen
// (or two points of the scene map to one). Not the image's corners: a strong
// barrel lens with k1 = −0.3 (ρ in half-diagonals, k2 = 0) reaches only
// ρ 0.70, and observations beyond it are what would refute it.
std::vector<FrameIndex> FoldingLenses(const Tracks& observed,
                                      const std::vector<RadialDistortion>& lenses);

// Whether some frame's FrameInfo carries a lens (the input described it).
bool HasLens(const Tracks& tracks);

// One lens per frame to start from: FrameInfo::lens where the input gave one;
// else no distortion (k1 = k2 = 0) about the image centre with the
// half-diagonal as unit when the frame's size is known, or about the centre of
// the box around every observation (its half-diagonal as unit) when not.
std::vector<RadialDistortion> StartingLenses(const Tracks& tracks);

}  // namespace psfm
