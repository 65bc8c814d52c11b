// The two solvers of an AdjustedProblem behind one interface: Ceres'
// Levenberg–Marquardt (its Schur solvers, the manifolds of ortho_manifolds.h
// and smooth_two_view_manifold.h, or the affine charts' coordinates) and
// psfm's own Schur LM with the gauge coarse space
// (schur_levenberg_marquardt.h). RunBundleAdjustment chooses one
// (ChooseBackend), asks it for the start's cost and the problem's size, runs
// it and reads a BackendRun; either moves the AdjustedProblem's parameters
// in place.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "adjusted_problem.h"
#include "psfm/ba/bundle_adjustment.h"

namespace psfm::ba_internal {

// The trust region and stopping rules both loops share, and the recorder.
struct BackendSettings : TrustRegionSettings {
  // After every iteration k ≥ 1 with its cost, the AdjustedProblem's cameras
  // and points holding the iterate (the cameras only when
  // options.record_normalized_cost: following the charts costs O(F)); false
  // stops the run (kUserStopped).
  std::function<bool(int iteration, double cost)> record;
};

// How a back end's run ended. kFailed: `message` says why (the parameters
// are then undefined; the caller restores the start).
struct BackendRun : LmRunReport {
  std::string ceres_message;  // empty for psfm's loop
  std::string ceres_report;
};

class BundleBackend {
 public:
  virtual ~BundleBackend() = default;
  // ½ Σ ρ(‖r‖²) (+ the norm residuals of kNormalized) at the current
  // parameters, px²; false when not finite.
  virtual bool Cost(double* cost) = 0;
  // The effective (tangent) parameters that move, and the residuals.
  virtual int NumParameters() const = 0;
  virtual std::int64_t NumResiduals() const = 0;
  virtual BackendRun Solve(const BackendSettings& settings) = 0;
};

// The back end for the resolved linear solver: psfm's loop for
// kIterativeSchur with kGaugeCoarse (except ORTHO on manifolds, and the lens
// models whose blocks span frames, kShared and kPerCamera), Ceres otherwise.
// *preconditioner: summary.preconditioner_used.
std::unique_ptr<BundleBackend> ChooseBackend(const BundleAdjustmentOptions& options,
                                             BundleLinearSolver solver,
                                             AdjustedProblem* problem,
                                             std::string* preconditioner);

std::unique_ptr<BundleBackend> MakeCeresBackend(const BundleAdjustmentOptions& options,
                                                BundleLinearSolver solver,
                                                AdjustedProblem* problem);
std::unique_ptr<BundleBackend> MakeSchurLmBackend(const BundleAdjustmentOptions& options,
                                                  AdjustedProblem* problem);

}  // namespace psfm::ba_internal
