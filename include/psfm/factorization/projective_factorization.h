// The complete-data factorization family of Mahamud et al.:
//  - Sturm–Triggs iterative factorization (Table I, §2.1): every iteration
//    rescales the rows (a frame's three rows together) and then the columns of
//    the scaled data matrix to unit norm, takes its best rank-4 approximation,
//    and re-estimates each depth by least squares. Not guaranteed to converge.
//  - The provably-convergent factorization F (Table III, §3): columns
//    normalized once; every iteration the rank-4 step, then for each point the
//    generalized eigenproblem R_jᵀR_j z = λ Q_jᵀQ_j z (largest λ); never
//    renormalized, so the algebraic error E never increases.
// Both work on Hartley-normalized coordinates (undone in every reported error
// and in the returned cameras) and need every track seen in every frame: with
// missing data they fail and point to the bilinear method.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/factorization/trivial_solution.h"

namespace psfm {

enum class InitialDepths {
  kUnit,      // z = 1: the rank-4 Tomasi–Kanade start
  kEpipolar,  // Sturm & Triggs 1996: chained through consecutive views' F and epipoles
  kGiven,     // ProjectiveFactorizationOptions::given_depths
};
const char* ToString(InitialDepths depths);
bool ParseInitialDepths(const std::string& name, InitialDepths* depths);
PSFM_ENUM_NAMES(InitialDepths, {InitialDepths::kUnit, "unit"},
                {InitialDepths::kEpipolar, "epipolar"}, {InitialDepths::kGiven, "given"});

enum class RankSolver {
  kSubspaceIteration,  // warm-started, O(m n) per iteration once warm; exact to 1e-13
  kFullSvd,            // a full SVD of the 3m x n matrix every iteration
};

struct ProjectiveFactorizationOptions {
  int max_iterations = 1000;
  // Stop when |E_k - E_{k-1}| <= function_tolerance * E_{k-1}.
  double function_tolerance = 1e-10;
  InitialDepths initial_depths = InitialDepths::kUnit;
  MatX given_depths;  // frames x tracks, for InitialDepths::kGiven
  RankSolver rank_solver = RankSolver::kSubspaceIteration;
  // Evaluate the reprojection errors in every record (O(p) each); off, only
  // the first and last records carry them.
  bool record_reprojection_errors = true;
  TrivialSolutionOptions trivial;
  IterationCallback callback;
  IterateObserver observer;

  bool Check(std::string* why) const;
};

struct ProjectiveFactorizationSummary : SolverSummary {
  std::string method;  // "sturm-triggs" or "factorization"
  // history: record 0 is the start (the rank-4 step on the initial depths); record k
  // follows iteration k. `cost` is E of the normalized data matrix.
  // F only: rank_step_costs[k-1] is E after the rank-4 step of iteration k
  // (iteration 1's is the start's, so rank_step_costs[0] == history[0].cost),
  // and the proof's chain rank_step_costs[k-1] >= history[k].cost >=
  // rank_step_costs[k] holds.
  std::vector<double> rank_step_costs;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  InitialDepths initial_depths = InitialDepths::kUnit;
  MatX depths;  // frames x tracks, projective depths of the normalized data
  CollapseMeasures collapse;  // at the end
  int rank_fallbacks = 0;     // subspace iterations that fell back to a full SVD
  double mean_rank_sweeps = 0.0;

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

ProjectiveFactorizationSummary RunSturmTriggs(const ProjectiveFactorizationOptions& options,
                                              const Tracks& tracks, Cameras* cameras,
                                              Points4* points);

ProjectiveFactorizationSummary RunConvergentFactorization(
    const ProjectiveFactorizationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points);

}  // namespace psfm
