// Radial lens distortion about a known centre, the model of issue "Real
// lenses" (the one COLMAP's SIMPLE_RADIAL / RADIAL and BAL use, with the
// radius in a unit of the caller's choice instead of the focal length, which
// a projective camera does not have):
//
//   x_d = c + (x_u − c) (1 + k1 ρ² + k2 ρ⁴),   ρ = |x_u − c| / unit,
//
// x_u the pinhole (undistorted) image point, x_d the observed one, both in
// pixels. With unit = f (pixels) and c the principal point, k1 and k2 are
// COLMAP's and BAL's; with unit = the image half-diagonal they are
// independent of the image size and of the zoom (`FocalNormalized` converts).
// Header-only: the distortion is templated on the scalar (double, ceres::Jet).
#pragma once

#include <cmath>
#include <limits>

#include "psfm/core/types.h"

namespace psfm {

struct RadialDistortion {
  Vec2 centre = Vec2::Zero();  // pixels
  double unit = 1.0;           // pixels per unit of ρ, > 0
  double k1 = 0.0, k2 = 0.0;

  bool IsIdentity() const { return k1 == 0.0 && k2 == 0.0; }
};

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

}  // namespace psfm
