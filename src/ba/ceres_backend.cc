// Ceres' Levenberg–Marquardt on an AdjustedProblem: one residual block per
// adjusted observation, the points on the unit sphere, the cameras by gauge
// (held, on Bartoli's manifolds, as affine chart coordinates, or free with
// the hallucinated norm residual of kNormalized), the lens blocks after them.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "bundle_backend.h"
#include "psfm/ba/ceres_loss.h"
#include "psfm/ba/ortho_manifolds.h"
#include "psfm/ba/reprojection_cost.h"
#include "psfm/ba/smooth_two_view_manifold.h"
#include "psfm/core/parallel.h"

namespace psfm::ba_internal {
namespace {

// The hallucinated measurement of kNormalized: w (‖m‖² − 1), w in pixels.
class CameraNormResidual final : public ceres::SizedCostFunction<1, 12> {
 public:
  explicit CameraNormResidual(double weight) : weight_(weight) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* m = parameters[0];
    double squared = 0.0;
    for (int k = 0; k < 12; ++k) squared += m[k] * m[k];
    residuals[0] = weight_ * (squared - 1.0);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int k = 0; k < 12; ++k) jacobians[0][k] = 2.0 * weight_ * m[k];
    }
    return std::isfinite(residuals[0]);
  }

 private:
  double weight_;
};

// Hands every iteration k ≥ 1 to BackendSettings::record. Record 0 is made
// before Solve: Ceres skips its callbacks for iteration 0 when the start
// already meets a tolerance.
class RecordingCallback final : public ceres::IterationCallback {
 public:
  // follow_charts: bring the problem's cameras up to date with the chart
  // coordinates Ceres moves before each record.
  RecordingCallback(const BackendSettings& settings, bool follow_charts, AdjustedProblem* problem)
      : settings_(settings), follow_charts_(follow_charts), problem_(problem) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !settings_.record) return ceres::SOLVER_CONTINUE;
    if (follow_charts_) problem_->UpdateFromCharts();
    if (!settings_.record(s.iteration, s.cost)) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

  bool stopped() const { return stopped_; }

 private:
  const BackendSettings& settings_;
  bool follow_charts_;
  AdjustedProblem* problem_;
  bool stopped_ = false;
};

ceres::LinearSolverType CeresSolver(BundleLinearSolver solver) {
  switch (solver) {
    case BundleLinearSolver::kDenseSchur: return ceres::DENSE_SCHUR;
    case BundleLinearSolver::kSparseSchur: return ceres::SPARSE_SCHUR;
    case BundleLinearSolver::kIterativeSchur: return ceres::ITERATIVE_SCHUR;
    case BundleLinearSolver::kAuto: break;  // resolved before
  }
  return ceres::DENSE_SCHUR;
}

Termination FromCeres(ceres::TerminationType type) {
  switch (type) {
    case ceres::CONVERGENCE: return Termination::kConverged;
    case ceres::NO_CONVERGENCE: return Termination::kMaxIterations;
    case ceres::USER_SUCCESS: return Termination::kUserStopped;
    default: return Termination::kFailed;
  }
}

class CeresBackend final : public BundleBackend {
 public:
  CeresBackend(const BundleAdjustmentOptions& options, BundleLinearSolver solver,
               AdjustedProblem* problem)
      : options_(options),
        solver_(solver),
        state_(*problem),
        loss_(MakeCeresLoss(options.loss, options.loss_scale_px)),
        problem_(ProblemOptions()),
        ordering_(std::make_shared<ceres::ParameterBlockOrdering>()) {
    AddReprojectionResiduals();
    SetCameraGauge();
    Order();
  }

  bool Cost(double* cost) override {
    return problem_.Evaluate(ceres::Problem::EvaluateOptions(), cost, nullptr, nullptr, nullptr);
  }

  int NumParameters() const override {
    int parameters = 0;
    for (TrackIndex t = 0; t < state_.num_tracks(); ++t) parameters += state_.adjusted[t] ? 3 : 0;
    for (FrameIndex f = 0; f < state_.num_frames(); ++f) {
      if (state_.frame_terms[f] == 0) continue;
      const double* block = CameraBlock(f);
      if (!problem_.IsParameterBlockConstant(block)) {
        parameters += problem_.ParameterBlockTangentSize(block);
      }
    }
    for (const std::array<double, 2>& k : state_.k) {
      if (problem_.HasParameterBlock(k.data()) && !problem_.IsParameterBlockConstant(k.data())) {
        parameters += 2;
      }
    }
    return parameters;
  }

  std::int64_t NumResiduals() const override { return problem_.NumResiduals(); }

  BackendRun Solve(const BackendSettings& settings) override {
    BackendRun run;
    ceres::Solver::Options solver_options;
    solver_options.minimizer_type = ceres::TRUST_REGION;
    solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver_options.linear_solver_type = CeresSolver(solver_);
    if (solver_ == BundleLinearSolver::kSparseSchur) {
      solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    }
    if (solver_ == BundleLinearSolver::kIterativeSchur) {
      solver_options.preconditioner_type =
          options_.iterative_preconditioner == IterativePreconditioner::kSchurJacobi
              ? ceres::SCHUR_JACOBI
              : ceres::JACOBI;
    }
    solver_options.linear_solver_ordering = ordering_;
    solver_options.num_threads = CeresThreads(options_.num_threads, options_.deterministic);
    solver_options.max_num_iterations = settings.max_iterations;
    solver_options.function_tolerance = settings.function_tolerance;
    solver_options.gradient_tolerance = settings.gradient_tolerance;
    solver_options.parameter_tolerance = settings.parameter_tolerance;
    solver_options.max_solver_time_in_seconds = 1e9;
    solver_options.max_trust_region_radius = settings.max_trust_region_radius;
    solver_options.initial_trust_region_radius = settings.initial_trust_region_radius;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    // The callback reads the iterate; Ceres keeps it at the best one so far.
    solver_options.update_state_every_iteration = true;
    RecordingCallback recorder(settings, options_.record_normalized_cost, &state_);
    solver_options.callbacks.push_back(&recorder);
    std::string invalid;
    if (!solver_options.IsValid(&invalid)) {
      run.message = "Ceres options: " + invalid;
      return run;
    }

    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem_, &summary);
    run.ceres_message = summary.message;
    run.ceres_report = summary.FullReport();
    run.jacobian_time_s = summary.jacobian_evaluation_time_in_seconds;
    run.residual_time_s = summary.residual_evaluation_time_in_seconds;
    run.linear_solver_time_s = summary.linear_solver_time_in_seconds;
    for (const ceres::IterationSummary& it : summary.iterations) {
      run.linear_solver_iterations += it.linear_solver_iterations;
    }
    run.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
    run.successful_steps = summary.num_successful_steps;
    run.unsuccessful_steps = summary.num_unsuccessful_steps;
    run.termination = FromCeres(summary.termination_type);
    if (recorder.stopped()) run.termination = Termination::kUserStopped;
    if (run.termination == Termination::kFailed) {
      run.message = "Ceres failed: " + summary.message;
      return run;
    }
    run.final_cost = summary.final_cost;
    state_.UpdateFromCharts();
    run.message = summary.message;
    return run;
  }

 private:
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options options;
    options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return options;
  }

  // The parameter block Ceres moves for camera f: its chart coordinates when
  // charted, its 12 entries otherwise.
  double* CameraBlock(FrameIndex f) const {
    return state_.charted(f) ? state_.chart_coordinates[f].data() : state_.m[f].data();
  }

  void AddReprojectionResiduals() {
    for (const ReprojectionTerm& t : state_.terms) {
      const double scale = state_.scale[t.frame];
      const AffineCameraChart* chart = state_.charted(t.frame) ? &state_.charts[t.frame] : nullptr;
      ceres::CostFunction* cost = nullptr;
      if (state_.lenses()) {
        const Vec2& c = state_.lens_centre[t.frame];
        const double unit = state_.lens_unit[t.frame];
        if (chart == nullptr) {
          cost = new DistortedReprojectionError<12>(t.x, t.y, scale, c, unit, nullptr);
        } else if (chart->tangent_size == 7) {
          cost = new DistortedReprojectionError<7>(t.x, t.y, scale, c, unit, chart);
        } else {
          cost = new DistortedReprojectionError<11>(t.x, t.y, scale, c, unit, chart);
        }
        problem_.AddResidualBlock(cost, loss_.get(), CameraBlock(t.frame),
                                  state_.P.col(t.track).data(),
                                  state_.k[state_.lens_block[t.frame]].data());
        continue;
      }
      if (chart == nullptr) {
        cost = new ProjectiveReprojectionError(t.x, t.y, scale);
      } else if (chart->tangent_size == 7) {
        cost = new ChartedReprojectionError<7>(t.x, t.y, scale, chart);
      } else {
        cost = new ChartedReprojectionError<11>(t.x, t.y, scale, chart);
      }
      problem_.AddResidualBlock(cost, loss_.get(), CameraBlock(t.frame),
                                state_.P.col(t.track).data());
    }
    for (TrackIndex t = 0; t < state_.num_tracks(); ++t) {
      if (state_.adjusted[t]) problem_.SetManifold(state_.P.col(t).data(), &sphere_);
    }
  }

  void SetCameraGauge() {
    const std::array<FrameIndex, 2>& reference = state_.reference_frames;
    for (FrameIndex f = 0; f < state_.num_frames(); ++f) {
      if (state_.frame_terms[f] == 0) continue;
      double* block = CameraBlock(f);
      switch (options_.gauge) {
        case Gauge::kFree: break;
        case Gauge::kNormalized:
          problem_.AddResidualBlock(
              new CameraNormResidual(options_.normalization_weight / state_.scale[f]), nullptr,
              block);
          break;
        case Gauge::kParfree:
          if (f == reference[0]) problem_.SetParameterBlockConstant(block);
          break;
        case Gauge::kOrtho:
          if (f == reference[0]) {
            problem_.SetParameterBlockConstant(block);
          } else if (state_.affine) {
            // Euclidean chart coordinates: no manifold.
          } else if (f == reference[1]) {
            if (options_.ortho_chart == OrthoChart::kSmooth) {
              manifolds_.push_back(std::make_unique<SmoothTwoViewManifold>());
            } else {
              manifolds_.push_back(std::make_unique<OrthoTwoViewManifold>());
            }
            problem_.SetManifold(block, manifolds_.back().get());
          } else {
            // A further view's scale is invisible in its residuals, so the
            // sphere of its 12 entries is a chart of the same 11-dimensional
            // set (the orthonormal representation reads the same from it).
            if (options_.ortho_chart == OrthoChart::kSmooth) {
              manifolds_.push_back(std::make_unique<ceres::SphereManifold<12>>());
            } else {
              manifolds_.push_back(std::make_unique<OrthoViewManifold>());
            }
            problem_.SetManifold(block, manifolds_.back().get());
          }
          break;
      }
    }
  }

  // Points first in the elimination order: they never share a residual.
  void Order() {
    for (TrackIndex t = 0; t < state_.num_tracks(); ++t) {
      if (state_.adjusted[t]) ordering_->AddElementToGroup(state_.P.col(t).data(), 0);
    }
    for (FrameIndex f = 0; f < state_.num_frames(); ++f) {
      if (state_.frame_terms[f] > 0) ordering_->AddElementToGroup(CameraBlock(f), 1);
    }
    // The lens blocks in a group of their own after the cameras': Ceres
    // orders the blocks of a group by address, and two vectors' relative
    // addresses vary with the heap (docs/determinism.md).
    for (std::array<double, 2>& k : state_.k) {
      if (!problem_.HasParameterBlock(k.data())) continue;
      ordering_->AddElementToGroup(k.data(), 2);
      if (options_.distortion == DistortionModel::kNone) problem_.SetParameterBlockConstant(k.data());
    }
    if (options_.distortion == DistortionModel::kPerFrame ||
        options_.distortion == DistortionModel::kPerCamera) {
      for (FrameIndex f : options_.held_lenses) {
        double* k = state_.k[state_.lens_block[f]].data();
        if (problem_.HasParameterBlock(k)) problem_.SetParameterBlockConstant(k);
      }
    }
  }

  const BundleAdjustmentOptions& options_;
  const BundleLinearSolver solver_;
  AdjustedProblem& state_;
  // Before the problem, which refers to them without owning them.
  const std::unique_ptr<ceres::LossFunction> loss_;
  ceres::SphereManifold<4> sphere_;
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds_;
  ceres::Problem problem_;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering_;
};

}  // namespace

std::unique_ptr<BundleBackend> MakeCeresBackend(const BundleAdjustmentOptions& options,
                                                BundleLinearSolver solver,
                                                AdjustedProblem* problem) {
  return std::make_unique<CeresBackend>(options, solver, problem);
}

}  // namespace psfm::ba_internal
