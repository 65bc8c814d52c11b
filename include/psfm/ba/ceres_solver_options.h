// The Ceres solver settings that the stages solved by Ceres directly (the
// turntable's adjustment, pOSE's reduced problem) take from their own options
// the same way: iterations, the three tolerances, threads, no logging.
#pragma once

#include <ceres/solver.h>

#include "psfm/core/parallel.h"

namespace psfm {

// Options: max_iterations, function_, gradient_ and parameter_tolerance,
// num_threads and deterministic, as every such stage's options name them.
template <typename Options>
ceres::Solver::Options CeresSolverOptions(const Options& options) {
  ceres::Solver::Options solver;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.num_threads = CeresThreads(options.num_threads, options.deterministic);
  solver.logging_type = ceres::SILENT;
  return solver;
}

}  // namespace psfm
