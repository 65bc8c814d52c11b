// The affine charts of ORTHO's gauge-fixed cameras (OrthoChart::kAffine).
//
// For a whole solve, a chart holds 12 − K entries of a camera at the values
// of an anchor and lets the other K move: m(δ) = anchor + Σ_k δ_k e_free[k].
// The held entries are those the camera's gauge orbit moves most
// independently at the anchor (full-pivot LU of the orbit's tangent
// directions), so the affine plane they leave is transversal to the orbit
// there: a slice of the gauge, with the parameter count of the minimal
// parameterization.
//   - A further view: the orbit is its scale, so its largest entry is held
//     (K = 11). The plane meets every camera whose held entry has the
//     anchor's sign once, up to scale: the same 11-dimensional set as the
//     orthonormal representation's, P ~ (U diag(1, σ1, σ2) Vᵀ | s).
//   - The second reference camera (the first is [I | 0]): the orbit is its
//     own scale, the relative scale of A and b, and the plane at infinity
//     A → A + b cᵀ, so five entries are held (K = 7): the two-view motion.
// RunBundleAdjustment returns the result in Bartoli's canonical frame
// (BringToOrthoGauge), where (U, V, σ) read as on the other charts.
//
// Why not a ceres::Manifold: Ceres multiplies every residual's 2 x 12 camera
// Jacobian by a manifold's 12 x K PlusJacobian in general-size code and
// evaluates Plus and PlusJacobian per step. Measured
// (docs/bundle_adjustment.md), that made ORTHO's Jacobian evaluation about
// 1.5x PARFREE's, and ORTHO slower than PARFREE. Here the parameter block is
// δ itself, Euclidean for Ceres, and ChartedReprojectionError picks K columns
// of the residual's Jacobian.
//
// The chart is fixed: a camera that turns far from its anchor (a held entry
// shrinking towards zero relative to the others) stretches it, and the plane
// stops meeting the camera's class where a held entry reaches zero. For a
// further view, whose held entry is its largest, that takes a turn of at
// least 17 degrees in R¹² (all entries equal in size), typically far more;
// RunBundleAdjustment warns when a chart ended stretched more than twice
// (Stretch).
#pragma once

#include <array>

#include <Eigen/Core>

#include "psfm/core/types.h"

namespace psfm {

struct AffineCameraChart {
  Vec12 anchor = Vec12::Zero();
  int tangent_size = 0;     // K: 11 (a further view) or 7 (the two-view camera)
  std::array<int, 12> free{};  // the first K: the entries δ moves, increasing

  // m(δ); δ has K = tangent_size entries.
  template <int K>
  void At(const double* delta, double* m) const {
    for (int i = 0; i < 12; ++i) m[i] = anchor[i];
    for (int k = 0; k < K; ++k) m[free[k]] += delta[k];
  }
  Vec12 At(const double* delta) const;

  // How much the chart is stretched at m (a camera on it): the largest ratio
  // of a held entry's share of the norm at the anchor to its share at m,
  // |a_h| / ‖a‖ over |m_h| / ‖m‖ (1 at the anchor; infinite where a held
  // entry reaches zero and the plane no longer meets m's class).
  double Stretch(const Vec12& m) const;

  // The 2 x K row-major Jacobian in δ of a residual whose 2 x 12 row-major
  // Jacobian in m is given: the columns of the free entries.
  template <int K>
  void Restrict(const double* jacobian_m, double* jacobian_delta) const {
    for (int k = 0; k < K; ++k) {
      jacobian_delta[k] = jacobian_m[free[k]];
      jacobian_delta[K + k] = jacobian_m[12 + free[k]];
    }
  }
};

// The chart at `anchor` (a row-major 3 x 4 camera) that holds the entries
// across the gauge orbit spanned by the columns of `orbit` (12 x D, 1 ≤ D ≤ 5,
// K = 12 − D). False when the anchor or orbit is not finite or the orbit
// directions are linearly dependent (no slice exists there).
bool MakeAffineChart(const Vec12& anchor, const Eigen::Matrix<double, 12, Eigen::Dynamic>& orbit,
                     AffineCameraChart* chart);

// The two kinds of ORTHO camera: a further view (orbit: its scale) and the
// second reference camera [A | b] with the first at [I | 0] (orbit: its scale,
// [A | 0], and [b cᵀ | 0] for the three c). False when the anchor is zero, or
// for the two-view camera when A or b is zero.
bool MakeViewChart(const Vec12& anchor, AffineCameraChart* chart);
bool MakeTwoViewChart(const Vec12& anchor, AffineCameraChart* chart);

}  // namespace psfm
