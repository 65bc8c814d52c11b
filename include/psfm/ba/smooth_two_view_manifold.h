// The second camera of Bartoli's canonical two-view frame on a smooth set, the
// chart that kOrtho uses by default (OrthoChart::kSmooth).
//
// With the first camera at [I | 0], Bartoli's second camera is
// P' = [u2 v1ᵀ − σ u1 v2ᵀ | u3] on the set {‖b‖ = 1, bᵀA = 0, σ_max(A) = 1}.
// Its normalization σ_max(A) = 1 fixes the one gauge freedom left besides the
// plane at infinity, the relative scale of A and b, and σ_max is not
// differentiable where the two non-zero singular values of A meet (σ = 1):
// the set has a cone point there, and the rotation chart of
// OrthoTwoViewManifold is polar coordinates about it (one direction moves P'
// by 1 − σ). Cameras with equal intrinsics have σ near 1 (house 0.91,
// corridor 0.998), so Levenberg–Marquardt works next to that singularity.
//
// This manifold fixes the same gauge with a Frobenius normalization instead:
//   S = {[A | b] : ‖b‖ = 1, bᵀA = 0, ‖A‖_F = ρ},
// ρ taken from the point x itself (Plus preserves it; Bartoli's cameras have
// ρ = √(1 + σ²)). S is a smooth 7-dimensional submanifold of R¹² wherever
// A ≠ 0, σ = 1 included, and its points are Bartoli's cameras up to the gauge
// [A | b] ~ [A / σ_max(A) | b]: DecomposeOrthoTwoView reads the same (U, V, σ)
// from both. Still 7 parameters, P' = [[e']x F | e'] with e' = b.
//
// Chart: Plus(x, δ) = π(x + B(x) δ), where B(x) is an orthonormal basis of the
// tangent space of S at x (the orthogonal complement of the five constraint
// gradients, by Householder QR, so a deterministic function of x) and π
// projects back: b ← b / ‖b‖, A ← A − b bᵀA, A ← ρ A / ‖A‖_F. PlusJacobian is
// B(x) exactly; Minus inverts Plus exactly (a 12 x 12 linear solve); the
// manifold invariants hold at every x of S. docs/ba_parameterization.md has
// the measurements that made this the default.
#pragma once

#include <ceres/manifold.h>

namespace psfm {

class SmoothTwoViewManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 12; }
  int TangentSize() const override { return 7; }
  // False when x (or y) has b = 0 or A = 0, or is not finite.
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace psfm
