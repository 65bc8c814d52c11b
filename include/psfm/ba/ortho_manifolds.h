// Bartoli's orthonormal representation of projective motion (ECCV 2002, §2-4)
// as ceres::Manifold s, and the change of projective frame that puts a
// reconstruction into the gauge these manifolds assume. The math, the sign and
// swap rules, the Jacobians and the places where the representation is
// singular are in docs/ba_parameterization.md.
//
// Every parameter block is the 12 entries of a camera M in row-major order,
// m = (row 1, row 2, row 3) (docs/conventions.md).
#pragma once

#include <string>

#include <ceres/manifold.h>

#include "psfm/core/types.h"

namespace psfm {

// The second camera of the canonical two-view frame (Bartoli §2.3, eq. (4)):
// with the first camera [I | 0],
//   P' = [u2 v1ᵀ − σ u1 v2ᵀ | u3],   U, V ∈ SO(3),
// where u_k, v_k are the columns of U, V. The set it lives on is
//   {[A | b] : ‖b‖ = 1, bᵀA = 0, σ_max(A) = 1, rank A = 2},
// and there σ = σ_2(A) ∈ (0, 1] (the ratio of the two non-zero singular values
// of the fundamental matrix [b]x A).
//
// Tangent (7): δ = (x1, x2, x3, y1, y2, y3, δσ). Plus moves to
//   U ← U R(x),  V ← V R(0, y2, y3),  σ v2 ← (σ + δσ) v2 + y1 v3,
// with R(w) = exp([w]x). y1 replaces the paper's rotation of V about v1: that
// rotation moves P' by σ y1, so it dies as σ → 0, while the additive y1 moves
// it by y1 at every σ (the two agree to first order up to the factor σ).
// When the update gives a σ-coefficient above 1, A is divided by it (the
// paper's swap rule), which keeps the output on the set; see the docs for what
// that rule preserves.
//
// At σ = 1 exactly the set has a conical point (σ_max is not differentiable
// where the two non-zero singular values meet): PlusJacobian there is the
// derivative from the σ < 1 side and has rank 6. This happens when F has
// equal singular values, e.g. for a pure translation between two views with
// the same intrinsics.
class OrthoTwoViewManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 12; }
  int TangentSize() const override { return 7; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// A further view (Bartoli §4.3): P = [H | s], H = U diag(1, σ1, σ2) Vᵀ,
// U, V ∈ SO(3), s ∈ R³, on the set {σ_max(H) = 1}. With det U = det V = +1, σ2
// carries the sign of det H: 1 ≥ σ1 ≥ |σ2|.
//
// Tangent (11): δ = (x1, x2, x3, y1, y2, y3, δ1, δ2, δs1, δs2, δs3). Plus moves to
//   U ← U R(x),  V ← V R(0, y2, y3),
//   diag(σ1, σ2) ← [σ1 + δ1, y1; 0, σ2 + δ2]  (the lower-right 2x2 block),
//   s ← s + δs,
// then divides the whole camera by σ_max(H) when that exceeds 1 (the paper's
// rescaling; the camera is the same up to a positive scale). As in the two-view
// case y1 replaces the rotation of V about v1, which, together with x1, only
// reaches the antisymmetric part of the (2,3) block when σ1 = |σ2|; with y1 the
// chart is regular for every H of rank ≥ 2 with σ1 < 1.
//
// At σ1 = 1 (the two largest singular values of H equal, H = I among them)
// σ_max(H) = 1 is not a smooth hypersurface: PlusJacobian there is the
// derivative on the σ1 < 1 side and has rank 10 (9 when |σ2| = 1 too, as for
// H = I).
class OrthoViewManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 12; }
  int TangentSize() const override { return 11; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// The orthonormal representations themselves, for building and reading
// cameras in these gauges.
struct OrthoTwoViewParameters {
  Mat3 U = Mat3::Identity();
  Mat3 V = Mat3::Identity();
  double sigma = 1.0;
};
struct OrthoViewParameters {
  Mat3 U = Mat3::Identity();
  Mat3 V = Mat3::Identity();
  double sigma1 = 1.0;
  double sigma2 = 1.0;
  Vec3 s = Vec3::Zero();
};

// [u2 v1ᵀ − σ u1 v2ᵀ | u3] and [U diag(1, σ1, σ2) Vᵀ | s]. U and V are taken
// as given (they should be rotations for the result to be on the sets).
Mat34 OrthoTwoViewCamera(const OrthoTwoViewParameters& p);
Mat34 OrthoViewCamera(const OrthoViewParameters& p);

// The representation the manifolds read from a camera on their set, with the
// deterministic sign choices of the docs (det U = det V = +1; for two views
// σ ∈ [0, 1] and u3 = b; for further views 1 ≥ σ1 ≥ |σ2|, the camera divided
// by σ_max(H) first). False when the camera is not finite, or its left 3x3 (or,
// for two views, its last column) is zero.
bool DecomposeOrthoTwoView(const Mat34& M, OrthoTwoViewParameters* p);
bool DecomposeOrthoView(const Mat34& M, OrthoViewParameters* p);

// Re-chooses the projective frame, (M_i, P_j) → (α_i M_i H, H⁻¹ P_j / ‖H⁻¹ P_j‖),
// so that cameras[first] is exactly [I | 0], cameras[second] lies on
// OrthoTwoViewManifold's set with 0 < σ ≤ 1, and every other camera has
// σ_max(left 3x3) = 1. Every α_i is positive and so is every point's scale, so
// projections and the signs of all projective depths m_i3·P_j are unchanged
// (up to rounding). Columns of points that are entirely NaN (tracks without a
// point) stay NaN.
//
// `first` and `second` should be two views with a good baseline that see many
// common points: the frame is built from camera first's pseudo-inverse and
// centre and from the epipole of that centre in `second`, so a short baseline
// makes H ill-conditioned. Prefer pairs whose fundamental matrix does not have
// two nearly equal singular values (σ close to 1), where the two-view
// manifold is near its conical point.
//
// Returns false, with *why set and nothing modified, when the input is not
// finite (cameras, or points other than all-NaN columns), when camera first
// has rank < 3, when the two cameras have (numerically) the same centre, when
// the fundamental matrix of the pair has rank < 2, or when some other camera's
// left 3x3 vanishes in the new frame. Throws UsageError for null pointers,
// indices out of range, or first == second.
bool BringToOrthoGauge(int first, int second, Cameras* cameras, Points4* points,
                       std::string* why);

}  // namespace psfm
