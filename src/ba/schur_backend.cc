// psfm's Schur LM (schur_levenberg_marquardt.h) on an AdjustedProblem: the
// problem's cameras move in their free entries (the affine charts' free
// entries, all 12, or none for a held reference camera), with each frame's
// lens as two more entries when kPerFrame fits them.
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "bundle_backend.h"

namespace psfm::ba_internal {
namespace {

class SchurLmBackend final : public BundleBackend {
 public:
  SchurLmBackend(const BundleAdjustmentOptions& options, AdjustedProblem* problem)
      : options_(options), state_(*problem) {
    const int F = state_.num_frames();
    problem_.cameras = &state_.m;
    problem_.points = &state_.P;
    problem_.terms = &state_.terms;
    problem_.scale = &state_.scale;
    problem_.free_entries.resize(F);
    problem_.loss = options.loss;
    problem_.loss_scale = options.loss_scale_px;
    if (state_.lenses()) {
      // One (k1, k2) block per frame (kShared and kPerCamera run Ceres').
      problem_.lens_centre = state_.lens_centre;
      for (double unit : state_.lens_unit) problem_.lens_inverse_unit2.push_back(1.0 / (unit * unit));
      problem_.lens_k = &state_.k;
      problem_.lens_free = options.distortion == DistortionModel::kPerFrame;
      if (problem_.lens_free && !options.held_lenses.empty()) {
        problem_.lens_held.assign(F, 0);
        for (FrameIndex f : options.held_lenses) problem_.lens_held[f] = 1;
      }
    }
    if (options.gauge == Gauge::kNormalized) {
      problem_.norm_weight.resize(F);
      for (FrameIndex f = 0; f < F; ++f) {
        problem_.norm_weight[f] = options.normalization_weight / state_.scale[f];
      }
    }
    const bool holds_reference = options.gauge == Gauge::kOrtho || options.gauge == Gauge::kParfree;
    for (FrameIndex f = 0; f < F; ++f) {
      if (state_.frame_terms[f] == 0) continue;
      std::vector<int>& free = problem_.free_entries[f];
      if (state_.charted(f)) {
        const AffineCameraChart& chart = state_.charts[f];
        free.assign(chart.free.begin(), chart.free.begin() + chart.tangent_size);
      } else if (!(holds_reference && f == state_.reference_frames[0])) {
        free.resize(12);
        std::iota(free.begin(), free.end(), 0);
      }
    }
    if (options.coarse_segment_frames > 0 && F > options.coarse_segment_frames) {
      problem_.coarse_segment.resize(F);
      for (FrameIndex f = 0; f < F; ++f) problem_.coarse_segment[f] = f / options.coarse_segment_frames;
    }
  }

  bool Cost(double* cost) override { return EvaluateCost(problem_, cost); }

  int NumParameters() const override {
    int parameters = 0;
    for (TrackIndex t = 0; t < state_.num_tracks(); ++t) parameters += state_.adjusted[t] ? 3 : 0;
    for (const std::vector<int>& free : problem_.free_entries) {
      parameters += static_cast<int>(free.size());
    }
    if (problem_.lens_free) {
      for (FrameIndex f = 0; f < state_.num_frames(); ++f) {
        if (state_.frame_terms[f] > 0 && (problem_.lens_held.empty() || !problem_.lens_held[f])) {
          parameters += 2;
        }
      }
    }
    return parameters;
  }

  std::int64_t NumResiduals() const override {
    int frames = 0;
    for (int n : state_.frame_terms) frames += n > 0;
    return 2 * static_cast<std::int64_t>(state_.terms.size()) +
           (options_.gauge == Gauge::kNormalized ? frames : 0);
  }

  BackendRun Solve(const BackendSettings& settings) override {
    SchurLmOptions lm;
    static_cast<TrustRegionSettings&>(lm) = settings;
    lm.point_iterations = options_.embedded_point_iterations;
    lm.callback = settings.record;
    BackendRun run;
    static_cast<LmRunReport&>(run) = SolveSchurLevenbergMarquardt(lm, &problem_);
    if (run.termination == Termination::kFailed) {
      run.message = "psfm's Levenberg–Marquardt failed: " + run.message;
    }
    return run;
  }

 private:
  const BundleAdjustmentOptions& options_;
  AdjustedProblem& state_;
  SchurLmProblem problem_;
};

}  // namespace

std::unique_ptr<BundleBackend> MakeSchurLmBackend(const BundleAdjustmentOptions& options,
                                                  AdjustedProblem* problem) {
  return std::make_unique<SchurLmBackend>(options, problem);
}

std::unique_ptr<BundleBackend> ChooseBackend(const BundleAdjustmentOptions& options,
                                             BundleLinearSolver solver,
                                             AdjustedProblem* problem,
                                             std::string* preconditioner) {
  const bool own_loop =
      solver == BundleLinearSolver::kIterativeSchur &&
      options.iterative_preconditioner == IterativePreconditioner::kGaugeCoarse &&
      (options.gauge != Gauge::kOrtho || problem->affine) &&
      !(problem->lenses() && (options.distortion == DistortionModel::kShared ||
                              options.distortion == DistortionModel::kPerCamera));
  *preconditioner =
      solver != BundleLinearSolver::kIterativeSchur ? ""
      : own_loop ? ToString(IterativePreconditioner::kGaugeCoarse)
      : options.iterative_preconditioner == IterativePreconditioner::kSchurJacobi
          ? ToString(IterativePreconditioner::kSchurJacobi)
          : ToString(IterativePreconditioner::kJacobi);
  if (own_loop) return MakeSchurLmBackend(options, problem);
  return MakeCeresBackend(options, solver, problem);
}

}  // namespace psfm::ba_internal
