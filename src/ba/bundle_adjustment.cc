#include "psfm/ba/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "adjusted_problem.h"
#include "bundle_backend.h"
#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"

namespace psfm {

const char* ToString(Gauge gauge) { return EnumToName(gauge); }

bool ParseGauge(const std::string& name, Gauge* gauge) { return ParseEnumName(name, gauge); }

const char* ToString(BundleLinearSolver solver) { return EnumToName(solver); }

bool ParseBundleLinearSolver(const std::string& name, BundleLinearSolver* solver) {
  return ParseEnumName(name, solver);
}

BundleLinearSolver DefaultBundleLinearSolver() { return BundleLinearSolver::kAuto; }

BundleLinearSolver ChooseBundleLinearSolver(int frames, const std::vector<int>& track_lengths) {
  double pairs = 0.0, observations = 0.0;
  for (int k : track_lengths) {
    pairs += static_cast<double>(k) * k;
    observations += k;
  }
  if (pairs > 16.0 * observations) return BundleLinearSolver::kIterativeSchur;
  if (frames <= 300) return BundleLinearSolver::kDenseSchur;
  return IsAvailable(BundleLinearSolver::kSparseSchur) ? BundleLinearSolver::kSparseSchur
                                                       : BundleLinearSolver::kIterativeSchur;
}

bool IsAvailable(BundleLinearSolver solver) {
  return solver != BundleLinearSolver::kSparseSchur ||
         ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
}

const char* ToString(OrthoChart chart) { return EnumToName(chart); }

bool ParseOrthoChart(const std::string& name, OrthoChart* chart) {
  return ParseEnumName(name, chart);
}

const char* ToString(IterativePreconditioner preconditioner) { return EnumToName(preconditioner); }

bool ParseIterativePreconditioner(const std::string& name, IterativePreconditioner* preconditioner) {
  return ParseEnumName(name, preconditioner);
}

bool BundleAdjustmentOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "BundleAdjustmentOptions: ");
  auto finite_nonnegative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (coarse_segment_frames < 0) return fail("coarse_segment_frames must be >= 0");
  if (embedded_point_iterations < 0) return fail("embedded_point_iterations must be >= 0");
  switch (gauge) {
    case Gauge::kOrtho:
    case Gauge::kFree:
    case Gauge::kNormalized:
    case Gauge::kParfree: break;
    default: return fail("unknown gauge");
  }
  switch (ortho_chart) {
    case OrthoChart::kAffine:
    case OrthoChart::kSmooth:
    case OrthoChart::kPaper: break;
    default: return fail("unknown ortho chart");
  }
  switch (linear_solver) {
    case BundleLinearSolver::kDenseSchur:
    case BundleLinearSolver::kSparseSchur:
    case BundleLinearSolver::kIterativeSchur:
    case BundleLinearSolver::kAuto: break;
    default: return fail("unknown linear solver");
  }
  switch (iterative_preconditioner) {
    case IterativePreconditioner::kJacobi:
    case IterativePreconditioner::kSchurJacobi:
    case IterativePreconditioner::kGaugeCoarse: break;
    default: return fail("unknown iterative preconditioner");
  }
  if (!IsAvailable(linear_solver)) {
    return fail(std::string(ToString(linear_solver)) +
                " needs a Ceres built with SuiteSparse; use dense_schur or iterative_schur");
  }
  switch (loss) {
    case RobustLoss::kNone:
    case RobustLoss::kHuber:
    case RobustLoss::kCauchy: break;
    default: return fail("unknown robust loss");
  }
  switch (distortion) {
    case DistortionModel::kNone:
    case DistortionModel::kShared:
    case DistortionModel::kPerFrame:
    case DistortionModel::kPerCamera: break;
    default: return fail("unknown distortion model");
  }
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(std::isfinite(loss_scale_px) && loss_scale_px > 0)) {
    return fail("loss_scale_px must be finite and > 0");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!finite_nonnegative(function_tolerance)) return fail("function_tolerance must be finite and >= 0");
  if (!finite_nonnegative(gradient_tolerance)) return fail("gradient_tolerance must be finite and >= 0");
  if (!finite_nonnegative(parameter_tolerance)) {
    return fail("parameter_tolerance must be finite and >= 0");
  }
  if (!(std::isfinite(initial_trust_region_radius) && initial_trust_region_radius >= 0 &&
        initial_trust_region_radius <= 1e10)) {
    return fail("initial_trust_region_radius must be in [0, 1e10] (0: by gauge)");
  }
  if (!(std::isfinite(normalization_weight) && normalization_weight > 0)) {
    return fail("normalization_weight must be finite and > 0");
  }
  const bool automatic = reference_frames[0] == -1 && reference_frames[1] == -1;
  const bool given = reference_frames[0] >= 0 && reference_frames[1] >= 0 &&
                     reference_frames[0] != reference_frames[1];
  if (!automatic && !given) {
    return fail("reference_frames must be {-1, -1} (automatic) or two distinct frames");
  }
  return true;
}

std::string BundleAdjustmentSummary::BriefReport() const {
  std::ostringstream out;
  out << "bundle adjustment (" << ToString(gauge) << ", " << num_adjusted_frames << " frames, "
      << num_adjusted_tracks << " tracks, " << num_parameters << " parameters): "
      << ToString(termination) << " after " << iterations << " iterations";
  if (termination != Termination::kFailed) {
    out << ", normalized cost " << initial_normalized_cost_px << " -> " << final_normalized_cost_px
        << " px";
  }
  const int left_out = tracks_nonfinite + tracks_single_view + tracks_at_infinity;
  if (left_out > 0) out << ", " << left_out << " tracks left out";
  out << ", " << time_s << " s";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points) {
  return RunBundleAdjustment(options, tracks, cameras, points, nullptr);
}

BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points,
                                            std::vector<RadialDistortion>* lenses) {
  if (lenses != nullptr && lenses->empty()) lenses = nullptr;
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  CheckStartFits(__func__, tracks, *cameras, *points);
  const int F = tracks.num_frames();
  const int N = tracks.num_tracks();
  for (FrameIndex f : options.reference_frames) {
    PSFM_CHECK_MSG(f < F, "reference frame " << f << " of " << F << " frames");
  }
  for (FrameIndex f : options.held_lenses) {
    PSFM_CHECK_MSG(f >= 0 && f < F, "held lens of frame " << f << " of " << F << " frames");
  }
  if (lenses != nullptr) {
    PSFM_CHECK_MSG(static_cast<int>(lenses->size()) == F,
                   lenses->size() << " lenses for " << F << " frames");
  }
  const std::vector<RadialDistortion> no_lenses;
  const std::vector<RadialDistortion>& lenses_in = lenses != nullptr ? *lenses : no_lenses;
  BundleAdjustmentSummary summary;
  summary.gauge = options.gauge;
  auto fail = [&](const std::string& message) {
    summary.termination = Termination::kFailed;
    summary.message = message;
    summary.time_s = SecondsSince(start);
    return summary;
  };

  // The problem: adjusted observations, gauge and charts.
  std::string failure;
  if (!ba_internal::CheckStartIsFinite(tracks, *cameras, lenses, &failure)) return fail(failure);
  summary.initial_stats = ReprojectionStats(tracks, *cameras, *points, lenses_in);
  summary.initial_normalized_cost_px = summary.initial_stats.normalized_cost_px;
  ba_internal::AdjustedProblem problem(tracks);
  if (!ba_internal::BuildAdjustedProblem(options, tracks, *cameras, *points, lenses, &problem,
                                         &summary, &failure)) {
    return fail(failure);
  }
  if (!ba_internal::PlaceInGauge(options, tracks, &problem, &summary, &failure)) {
    return fail(failure);
  }

  // The back end: by the linear solver, Ceres' or psfm's own loop for the
  // gauge coarse space (schur_levenberg_marquardt.h).
  BundleLinearSolver solver = options.linear_solver;
  if (solver == BundleLinearSolver::kAuto) {
    std::vector<int> lengths(tracks.num_tracks(), 0);
    for (const ba_internal::ReprojectionTerm& t : problem.terms) ++lengths[t.track];
    solver = ChooseBundleLinearSolver(summary.num_adjusted_frames, lengths);
  }
  summary.linear_solver_used = solver;
  const std::unique_ptr<ba_internal::BundleBackend> backend =
      ba_internal::ChooseBackend(options, solver, &problem, &summary.preconditioner_used);

  // Record 0.
  double initial_cost = 0.0;
  if (!backend->Cost(&initial_cost) || !std::isfinite(initial_cost)) {
    return fail("the cost is not finite at the start");
  }
  summary.initial_cost = summary.final_cost = initial_cost;
  {
    IterationRecord r;
    r.iteration = 0;
    r.cost = initial_cost;
    problem.Errors(&r);
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
  }
  summary.num_parameters = backend->NumParameters();
  summary.num_residuals = backend->NumResiduals();

  const bool stop_at_start =
      options.callback && options.callback(summary.history[0]) == CallbackReturn::kStop;
  if (stop_at_start || options.max_iterations == 0) {
    summary.termination = stop_at_start ? Termination::kUserStopped : Termination::kMaxIterations;
    summary.message = stop_at_start ? "stopped by the callback at the start" : "max_iterations is 0";
  } else {
    ba_internal::BackendSettings settings;
    settings.max_iterations = options.max_iterations;
    settings.function_tolerance = options.function_tolerance;
    settings.gradient_tolerance = options.gradient_tolerance;
    settings.parameter_tolerance = options.parameter_tolerance;
    settings.initial_trust_region_radius =
        options.initial_trust_region_radius > 0 ? options.initial_trust_region_radius
        : options.gauge == Gauge::kOrtho      ? 1e6
                                              : 1e4;
    // Keeps LM's damping above 1e-10 of diag(JᵀJ): the free gauges leave the
    // normal equations singular along the gauge, and with Ceres' default cap
    // (1e16) the damped system loses positive definiteness near the optimum
    // (failed Cholesky steps, measured with robust losses); the minimal gauge
    // does not notice the cap.
    settings.max_trust_region_radius = 1e10;
    settings.record = [&](int iteration, double cost) {
      IterationRecord r;
      r.iteration = iteration;
      r.cost = cost;
      if (options.record_normalized_cost) problem.Errors(&r);
      r.time_s = SecondsSince(start);
      summary.history.push_back(r);
      return !(options.callback && options.callback(r) == CallbackReturn::kStop);
    };
    // Either loop leaves the parameters as they end; keep the start to give
    // back on failure.
    const ba_internal::CameraBlocks start_m = problem.m;
    const Points4 start_P = problem.P;
    const auto solve_start = SteadyNow();
    const ba_internal::BackendRun run = backend->Solve(settings);
    summary.solver_time_s = SecondsSince(solve_start);
    summary.ceres_message = run.ceres_message;
    summary.ceres_report = run.ceres_report;
    summary.jacobian_time_s = run.jacobian_time_s;
    summary.residual_time_s = run.residual_time_s;
    summary.linear_solver_time_s = run.linear_solver_time_s;
    summary.linear_solver_iterations = run.linear_solver_iterations;
    summary.iterations = run.iterations;
    summary.successful_steps = run.successful_steps;
    summary.unsuccessful_steps = run.unsuccessful_steps;
    summary.termination = run.termination;
    if (run.termination == Termination::kFailed) {
      problem.m = start_m;
      problem.P = start_P;
      summary.history.resize(1);
      return fail(run.message);
    }
    summary.final_cost = run.final_cost;
    summary.message = run.message;
    if (problem.affine) ba_internal::LeaveAffineCharts(tracks, &problem, &summary);
    // Ceres runs no callback for the iteration that meets a tolerance.
    const int last = summary.iterations;
    if (summary.history.back().iteration != last) {
      IterationRecord r;
      r.iteration = last;
      r.cost = summary.final_cost;
      r.time_s = SecondsSince(start);
      summary.history.push_back(r);
    }
  }
  IterationRecord& final_record = summary.history.back();
  if (!std::isfinite(final_record.normalized_cost_px)) problem.Errors(&final_record);

  ba_internal::WriteBack(options, problem, cameras, points, lenses);
  summary.final_stats = ReprojectionStats(tracks, *cameras, *points, lenses_in);
  summary.final_normalized_cost_px = summary.final_stats.normalized_cost_px;
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace psfm
