// A start for bundle adjustment from anywhere, random cameras included: the
// pseudo object space error (pOSE; Hong & Zach, CVPR 2018) minimized by
// variable projection, then continued toward the projective objective.
//
// With points X_j = (x_j, 1) and camera rows m_1, m_2, m_3, each observation
// (u, v) contributes
//   η ‖(m_1·X − u m_3·X, m_2·X − v m_3·X)‖² + (1 − η) ‖(m_1·X − u, m_2·X − v)‖²:
// the object space error of a projective camera blended with the affine
// error. Both are linear in x_j given the cameras, so each track's point is
// eliminated in closed form (a 3 × 3 least-squares problem) and
// Levenberg–Marquardt runs on the cameras alone, with the reduced residual's
// Jacobian of Kaufman (the projection of the fixed-point Jacobian onto the
// complement of the point's columns). Small η has a wide basin (the affine
// term dominates); the schedule then raises η step by step, each solve
// warm-started from the last, so that bundle adjustment begins near a
// projective optimum rather than at the pOSE one (measured in
// docs/benchmarks.md: from random starts on the trimmed dinosaur, pOSE at
// η = 0.1 followed directly by bundle adjustment never reached the best
// known optimum; with the continuation it does on most seeds).
//
// Coordinates are Hartley-normalized per frame inside; cameras are returned
// in pixels. Tracks seen fewer than twice, or whose point the cameras do not
// determine, get NaN points.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct PoseInitializationOptions {
  // η of each successive solve, each in (0, 1), increasing.
  std::vector<double> eta_schedule = {0.1, 0.5, 0.9, 0.99, 0.999};
  // Levenberg–Marquardt iterations per solve, and its tolerances.
  int max_iterations = 300;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  int num_threads = 1;
  // Called after every solve of the schedule (record k: after η_k; record 0
  // is the start), with the normalized reprojection cost in pixels.
  IterationCallback callback;

  bool Check(std::string* why) const;
};

struct PoseInitializationSummary {
  Termination termination = Termination::kFailed;
  std::string message;
  int iterations = 0;  // Levenberg–Marquardt iterations over the whole schedule
  std::vector<IterationRecord> history;  // the start, then one record per solve run; cost: the pOSE cost at its η
  int tracks_without_point = 0;
  // Solves that could not start at the barrier of undetermined points and
  // ran with a ridge instead (pose_initialization.cc, SolvePoint).
  int ridge_solves = 0;
  double time_s = 0.0;

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// `cameras` (pixels, one per frame) is the start and receives the result;
// `points` receives one point per track. A non-finite start camera fails the
// run (draw a random one instead: the method does not need a good start).
PoseInitializationSummary RunPoseInitialization(const PoseInitializationOptions& options,
                                                const Tracks& tracks, Cameras* cameras,
                                                Points4* points);

}  // namespace psfm
