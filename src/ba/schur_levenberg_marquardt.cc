#include "schur_levenberg_marquardt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gauge_coarse_space.h"
#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"
#include "reduced_camera_system.h"
#include "schur_residuals.h"

namespace psfm::ba_internal {
namespace {

using schur::GaugeCoarseSpace;
using schur::LensBlocks;
using schur::ReducedCameraSystem;
using schur::SchurResiduals;
using Eigen::VectorXd;

constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kMinTrustRegionRadius = 1e-32;

// CG's preconditioner: block Jacobi, plus the coarse space once built.
template <int B>
void Precondition(const ReducedCameraSystem<B>& system, const GaugeCoarseSpace<B>& coarse,
                  const VectorXd& r, VectorXd* z) {
  system.PreconditionBlocks(r, z);
  coarse.AddCorrection(r, z);
}

// Preconditioned CG on S x = b from x = 0, stopped by the Nash–Sofer test on
// Q(x) = ½ xᵀ S x − bᵀ x. Returns the iterations.
template <int B>
int ConjugateGradients(const ReducedCameraSystem<B>& system, const GaugeCoarseSpace<B>& coarse,
                       const VectorXd& b, double eta, int max_iterations, VectorXd* x) {
  x->setZero(b.size());
  VectorXd r = b, z, p, q;
  Precondition(system, coarse, r, &z);
  p = z;
  double rz = r.dot(z);
  double Q0 = 0.0;
  int i = 0;
  while (i < max_iterations) {
    ++i;
    system.Multiply(p, &q);
    const double pq = p.dot(q);
    if (!(pq > 0.0) || !std::isfinite(pq)) break;
    const double alpha = rz / pq;
    x->noalias() += alpha * p;
    r.noalias() -= alpha * q;
    const double Q1 = -0.5 * x->dot(b + r);
    if (Q1 < 0.0 && i * (Q1 - Q0) / Q1 < eta) break;
    Q0 = Q1;
    Precondition(system, coarse, r, &z);
    const double rz_next = r.dot(z);
    if (!(rz_next > 0.0)) break;
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return i;
}

}  // namespace

namespace {

template <int B>
SchurLmSummary Solve(const SchurLmOptions& options, SchurLmProblem* problem) {
  SchurLmSummary summary;
  SchurResiduals<B> residuals(*problem);
  ReducedCameraSystem<B> system(residuals);
  GaugeCoarseSpace<B> coarse_space(residuals, system);
  CameraBlocks& m = *problem->cameras;
  Points4& P = *problem->points;
  // The lenses the residuals see (none for a pinhole problem); moved with B = 14.
  LensBlocks no_lenses;
  LensBlocks& k = problem->lens_k != nullptr ? *problem->lens_k : no_lenses;

  double cost = 0.0;
  auto timed = SteadyNow();
  if (!residuals.Cost(m, P, &k, &cost)) {
    summary.message = "the cost is not finite at the start";
    return summary;
  }
  summary.residual_time_s += SecondsSince(timed);
  summary.initial_cost = summary.final_cost = cost;
  // Linearizes at the current iterate; true (the summary says converged) when
  // the gradient is below its tolerance there.
  auto linearize_converged = [&](const char* message) {
    const auto linearized = SteadyNow();
    residuals.Linearize();
    summary.jacobian_time_s += SecondsSince(linearized);
    if (residuals.GradientMaxNorm() > options.gradient_tolerance) return false;
    summary.termination = Termination::kConverged;
    summary.message = message;
    return true;
  };
  if (linearize_converged("gradient tolerance reached at the start")) return summary;
  // Per segment, the gauge directions are not null directions of S even
  // when every camera is free (only their sum over the segments is).
  const bool coarse = options.coarse_space &&
                      (residuals.has_held_entries() || !problem->coarse_segment.empty());
  summary.used_coarse_space = coarse;

  double radius = options.initial_trust_region_radius;
  double decrease_factor = 2.0;
  CameraBlocks candidate_m;
  Points4 candidate_P;
  LensBlocks candidate_k;
  VectorXd dc;
  std::vector<Vec3> dp;
  summary.termination = Termination::kMaxIterations;
  summary.message = "maximum number of iterations reached";
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    summary.iterations = iteration;
    timed = SteadyNow();
    system.SetDamping(1.0 / radius);
    if (coarse) coarse_space.Build();
    const VectorXd b = system.Rhs();
    summary.linear_solver_iterations +=
        ConjugateGradients(system, coarse_space, b, options.eta, options.max_cg_iterations, &dc);
    system.BackSubstitute(dc, &dp);
    const double model_change = system.ModelCostChange(dc, dp);
    summary.linear_solver_time_s += SecondsSince(timed);

    candidate_m = m;
    candidate_P = P;
    candidate_k = k;
    double step_norm = 0.0;
    residuals.Step(dc, dp, &candidate_m, &candidate_P, &candidate_k, &step_norm);
    bool done = false;
    if (step_norm <= options.parameter_tolerance * (residuals.StateNorm() + options.parameter_tolerance)) {
      summary.termination = Termination::kConverged;
      summary.message = "parameter tolerance reached";
      done = true;
    } else {
      double candidate_cost = 0.0;
      timed = SteadyNow();
      if (options.point_iterations > 0) {
        residuals.RefinePoints(candidate_m, &candidate_k, &candidate_P, options.point_iterations);
      }
      const bool finite = residuals.Cost(candidate_m, candidate_P, &candidate_k, &candidate_cost);
      summary.residual_time_s += SecondsSince(timed);
      const double rho = finite && model_change > 0.0 ? (cost - candidate_cost) / model_change
                                                      : -std::numeric_limits<double>::infinity();
      if (rho > kMinRelativeDecrease) {
        ++summary.successful_steps;
        const double decrease = cost - candidate_cost;
        std::swap(m, candidate_m);
        std::swap(P, candidate_P);
        std::swap(k, candidate_k);
        const double previous = cost;
        cost = candidate_cost;
        radius = std::min(options.max_trust_region_radius,
                          radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
        decrease_factor = 2.0;
        if (decrease <= options.function_tolerance * previous) {
          summary.termination = Termination::kConverged;
          summary.message = "function tolerance reached";
          done = true;
        } else if (linearize_converged("gradient tolerance reached")) {
          done = true;
        }
      } else {
        ++summary.unsuccessful_steps;
        if (finite && std::abs(cost - candidate_cost) <= options.function_tolerance * cost) {
          summary.termination = Termination::kConverged;
          summary.message = "function tolerance reached";
          done = true;
        }
        radius /= decrease_factor;
        decrease_factor *= 2.0;
        if (radius < kMinTrustRegionRadius) {
          summary.termination = Termination::kConverged;
          summary.message = "minimum trust region radius reached";
          done = true;
        }
      }
    }
    summary.final_cost = cost;
    if (options.callback && !options.callback(iteration, cost)) {
      if (!done) {
        summary.termination = Termination::kUserStopped;
        summary.message = "stopped by the callback";
      }
      break;
    }
    if (done) break;
  }
  return summary;
}

template <int B>
ReducedCameraSystemForTest DenseReducedCameraSystem(const SchurLmProblem& problem, double lambda) {
  SchurResiduals<B> residuals(problem);
  ReducedCameraSystem<B> system(residuals);
  GaugeCoarseSpace<B> coarse(residuals, system);
  residuals.Linearize();
  system.SetDamping(lambda);
  coarse.Build();
  ReducedCameraSystemForTest out;
  const int n = system.size();
  out.S.resize(n, n);
  VectorXd e = VectorXd::Zero(n), y;
  for (int i = 0; i < n; ++i) {
    e(i) = 1.0;
    system.Multiply(e, &y);
    out.S.col(i) = y;
    e(i) = 0.0;
  }
  out.Z = coarse.Z();
  out.coarse = coarse.coarse();
  out.rhs = system.Rhs();
  return out;
}

}  // namespace

// Cameras whose lens moves get two more entries in their block.
SchurLmSummary SolveSchurLevenbergMarquardt(const SchurLmOptions& options, SchurLmProblem* problem) {
  PSFM_CHECK(problem != nullptr && problem->cameras != nullptr && problem->points != nullptr &&
             problem->terms != nullptr && problem->scale != nullptr);
  PSFM_CHECK(problem->free_entries.size() == problem->cameras->size());
  PSFM_CHECK(problem->lens_centre.empty() || problem->lens_k != nullptr);
  return problem->lens_free ? Solve<14>(options, problem) : Solve<12>(options, problem);
}

bool EvaluateCost(const SchurLmProblem& problem, double* cost) {
  return SchurResiduals<12>(problem).Cost(*problem.cameras, *problem.points, problem.lens_k, cost);
}

ReducedCameraSystemForTest BuildReducedCameraSystemForTest(const SchurLmProblem& problem,
                                                           double lambda) {
  return problem.lens_free ? DenseReducedCameraSystem<14>(problem, lambda)
                           : DenseReducedCameraSystem<12>(problem, lambda);
}

}  // namespace psfm::ba_internal
