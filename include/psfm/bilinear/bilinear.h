// The iterative bilinear algorithm of Mahamud et al. (Table IV, §4), the only
// method of the paper that handles missing data:
//   E = Σ_ij |p_ij × (M_i P_j)|²  over the observed (i, j),
// with p_ij Hartley-normalized and scaled to unit norm, |M_i| = |P_j| = 1,
// minimized by alternating exact per-camera steps (the smallest eigenvector of
// the 12x12 C_iᵀC_i = Σ_j (I − p pᵀ) ⊗ P_j P_jᵀ) and per-point steps (of the
// 4x4 D_jᵀD_j = Σ_i M_iᵀ (I − p pᵀ) M_i). Neither C_i nor D_j is formed.
//
// Beyond the paper (docs/bilinear.md):
//  - gauge conditioning: every `conditioning_interval` iterations the
//    projective frame is re-chosen so that the points' second-moment matrix is
//    the identity (P ← H P, M ← M H⁻¹, renormalized). Reprojection errors are
//    unchanged; E is not gauge invariant, and in a badly conditioned frame its
//    minimization drifts toward the trivial zeros of Mahamud §6 (cameras losing
//    rank, points sinking into camera kernels). This stops that drift, at the
//    price of E's monotonicity across conditioning steps;
//  - safeguarded extrapolation along the last step, kept only when E falls;
//  - threads for the independent per-camera and per-point steps, with results
//    identical for any thread count.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/factorization/trivial_solution.h"

namespace psfm {

struct BilinearOptions {
  int max_iterations = 200;
  // Stop when |E_k − E_{k−1}| <= function_tolerance · E_{k−1}.
  double function_tolerance = 1e-10;
  int num_threads = 1;
  // Re-condition the projective frame every this many iterations; 0 = never
  // (the paper's algorithm, with E monotone throughout).
  int conditioning_interval = 1;
  // Reweight every observation by |p|² / (m_3 · P)² at the start of each
  // iteration, so that E approximates the reprojection error instead of
  // weighting observations by their depth². Off (default): the paper's E.
  // Measured (docs/bilinear.md): closer to the optimum on house and corridor,
  // but it drifts on the trimmed dinosaur over 1000 iterations.
  bool depth_reweighting = false;
  // Try x + ω (x − x_prev) after each iteration, keep it if E is lower.
  bool extrapolation = true;
  double max_extrapolation = 8.0;  // cap on ω (doubled on success, reset on failure)
  // Record E after each camera pass too (one more O(p) pass per iteration).
  bool record_half_steps = false;
  // Mean and max reprojection errors in every record (one more pass over the
  // observations per iteration); the normalized cost is recorded regardless.
  bool record_reprojection_errors = true;
  // E is algebraic: it weighs each observation by its depth², and lower E can
  // be had by sinking a frame's points toward its camera centre (Mahamud §6)
  // while their reprojection errors grow without bound — on tracks that no
  // projective model fits well (the non-rigid unwrap-mosaic boy: 1.6 → 640 px
  // in 10 iterations) the iterates head there at once. Stop as soon as the
  // normalized cost exceeds this multiple of the lowest of the run (or of
  // 1e-6 px, whichever is larger: below that it is rounding), and return
  // the iterate that had the lowest (termination kSafeguard, warning
  // `reprojection_growth`). Infinity: never (the paper's algorithm). E's own
  // rise of the normalized cost from a pixel-optimal start is ≤ 1.2× on the
  // shared real sets (docs/bilinear.md).
  double max_reprojection_growth = 2.0;
  TrivialSolutionOptions trivial;
  IterationCallback callback;
  IterateObserver observer;

  bool Check(std::string* why) const;
};

struct BilinearSummary : SolverSummary {
  // history: record 0 is the start; record k follows iteration k; `cost` is E (with
  // depth_reweighting, E under the weights of that iteration).
  // With record_half_steps: E at the start of iteration k (after the previous
  // iteration's extrapolation and conditioning) in start_costs[k−1], after
  // its camera pass in camera_step_costs[k−1]; then
  // start_costs[k−1] >= camera_step_costs[k−1] >= history[k].cost.
  std::vector<double> start_costs;
  std::vector<double> camera_step_costs;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int extrapolations_tried = 0;
  int extrapolations_accepted = 0;
  int conditionings = 0;
  int cameras_filled = 0;  // given as non-finite, estimated by a camera step first
  int points_filled = 0;   // given as non-finite, estimated by a point step first
  CollapseMeasures collapse;
  // The iteration whose iterate was returned: `iterations`, except after the
  // safeguard (the one with the lowest normalized cost).
  int returned_iteration = 0;

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// `cameras` (pixels) and `points` hold the start and receive the result.
// Non-finite cameras are first estimated from the finite points, then
// non-finite points from the cameras; a frame or track that cannot be
// estimated that way fails the run, naming it.
BilinearSummary RunBilinear(const BilinearOptions& options, const Tracks& tracks, Cameras* cameras,
                            Points4* points);

}  // namespace psfm
