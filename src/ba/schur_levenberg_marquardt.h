// psfm's own Levenberg–Marquardt for projective bundle adjustment, with
// conjugate gradients on the implicit Schur complement (points eliminated)
// preconditioned by block Jacobi plus a coarse space of gauge directions.
// RunBundleAdjustment uses it for IterativePreconditioner::kGaugeCoarse.
//
// Why it exists: a gauge fixed by holding cameras (ORTHO's [I | 0] and its
// two-view camera, PARFREE's constant camera) makes every step carry a global
// gauge correction, the same change of projective frame spread over all the
// other cameras. Block-Jacobi CG assembles such a smooth, global mode slowly:
// measured on a ring of 192 000 observations, about 4x FREE's CG iterations
// for the same step quality (docs/bundle_adjustment.md). Adding the 16
// directions M_i ↦ M_i E (E a 4 x 4 generator) as a coarse space,
//   M⁻¹ r = B⁻¹ r + Z (Zᵀ S Z)⁺ Zᵀ r,
// gives CG that mode in one shot. Ceres 2.1's ITERATIVE_SCHUR takes no user
// preconditioner, hence this loop. It follows Ceres' LM: Jacobi column
// scaling from the first Jacobian, damping diag(JᵀJ) clamped to [1e-6, 1e32]
// over the trust-region radius, the radius rule μ ← μ / max(1/3, 1 − (2ρ − 1)³)
// on success and halving with doubling factor on failure, steps accepted
// when ρ > 1e-3, CG stopped by the Nash–Sofer test with η = 0.1.
//
// Zᵀ S Z costs O(observations) with 4 x 4 sums per point: for a camera whose
// free entries span all but its scale, J_m vec(M E) = J_P E P (moving the
// camera by E is moving the point by −E), so its rows of S Z are Kronecker
// products of the point Jacobian with P (the derivation is in
// docs/bundle_adjustment.md). Cameras with more entries held (ORTHO's two-view
// camera) are summed explicitly.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/iteration.h"
#include "psfm/core/types.h"

namespace psfm::ba_internal {

using CameraBlocks = std::vector<Vec12, Eigen::aligned_allocator<Vec12>>;

// An adjusted observation in the normalized coordinates of its frame.
struct ReprojectionTerm {
  FrameIndex frame;
  TrackIndex track;
  double x, y;
};

struct SchurLmProblem {
  CameraBlocks* cameras = nullptr;  // normalized cameras, row-major; moved in place
  Points4* points = nullptr;        // unit points; the columns with terms move
  const std::vector<ReprojectionTerm>* terms = nullptr;
  const std::vector<double>* scale = nullptr;  // per frame: the Hartley scale (px → normalized)
  // Per camera, the entries that move, increasing; empty: constant. The held
  // entries stay as they are (an affine chart through the start).
  std::vector<std::vector<int>> free_entries;
  // Per camera, w of the hallucinated residual w (‖m‖² − 1) (kNormalized); 0: none.
  std::vector<double> norm_weight;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 1.0;  // pixels
  // Radial distortion (core/lens.h), per frame in its normalized coordinates:
  // the projections are distorted before they are compared with the terms.
  // Empty: pinhole cameras. lens_k: each frame's (k1, k2), moved in place
  // (two more entries in each camera's block) when lens_free, held otherwise.
  std::vector<Vec2> lens_centre;
  std::vector<double> lens_inverse_unit2;
  std::vector<std::array<double, 2>>* lens_k = nullptr;
  bool lens_free = false;
  std::vector<char> lens_held;  // with lens_free: per frame, its lens stays (empty: none)
  // Per camera, its segment of the coarse space (0, 1, …): the 16 gauge
  // directions are repeated for each segment's cameras (a two-level
  // preconditioner for long sequences and loops). Empty: one segment.
  std::vector<int> coarse_segment;
};

// The trust region and stopping rules of a Levenberg–Marquardt loop, with
// Ceres' meanings (both back ends of bundle_backend.h read them).
struct TrustRegionSettings {
  int max_iterations = 200;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  double initial_trust_region_radius = 1e4;
  double max_trust_region_radius = 1e10;
};

struct SchurLmOptions : TrustRegionSettings {
  double eta = 0.1;  // CG's forcing: Nash–Sofer test i (Q_i − Q_{i−1}) / Q_i < η
  int max_cg_iterations = 500;
  // Add the gauge coarse space when some camera holds entries (a fixed gauge).
  // With every camera free the gauge directions are null directions of S,
  // damped only: the right-hand side has no component along them to solve for.
  bool coarse_space = true;
  // Embedded point iterations: after each step, before its cost is taken,
  // every moving point is refined alone for the new cameras by up to this
  // many Gauss–Newton steps (RefinePoints in the .cc). 0: the plain joint step.
  int point_iterations = 0;
  // After every iteration (accepted or rejected step) with its number and the
  // cost of the current iterate, which the problem's cameras and points hold;
  // false stops the run (kUserStopped).
  std::function<bool(int iteration, double cost)> callback;
};

// How a Levenberg–Marquardt run ended and where its time went (both back
// ends of bundle_backend.h report it).
struct LmRunReport {
  Termination termination = Termination::kFailed;
  std::string message;
  int iterations = 0;
  int successful_steps = 0;
  int unsuccessful_steps = 0;
  double final_cost = 0.0;  // ½ Σ ρ(‖r‖²) (+ ½ Σ norm residuals²), px²
  double jacobian_time_s = 0.0;
  double residual_time_s = 0.0;
  double linear_solver_time_s = 0.0;
  int linear_solver_iterations = 0;
};

struct SchurLmSummary : LmRunReport {
  double initial_cost = 0.0;
  bool used_coarse_space = false;
};

// ½ Σ ρ(‖r‖²) (+ ½ Σ norm residuals²) at the problem's iterate, in px²;
// false when it is not finite.
bool EvaluateCost(const SchurLmProblem& problem, double* cost);

// Minimizes from the problem's cameras and points, which receive the best
// iterate (the start when no step succeeded). kFailed when the cost is not
// finite at the start.
SchurLmSummary SolveSchurLevenbergMarquardt(const SchurLmOptions& options, SchurLmProblem* problem);

// The reduced camera system at the problem's current iterate, for tests:
// S (with damping λ on the Jacobi-scaled diagonal), its coarse basis Z and
// Zᵀ S Z by the O(observations) formula. Cameras are padded to 12 slots each
// (a held entry's slot is zero), plus 2 for the lens with lens_free, so S is
// 12 F x 12 F (14 F x 14 F).
struct ReducedCameraSystemForTest {
  Eigen::MatrixXd S;
  Eigen::MatrixXd Z;
  Eigen::MatrixXd coarse;  // Zᵀ S Z by the formula
  Eigen::VectorXd rhs;
};
ReducedCameraSystemForTest BuildReducedCameraSystemForTest(const SchurLmProblem& problem,
                                                           double lambda);

}  // namespace psfm::ba_internal
