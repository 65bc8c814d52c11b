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
  // false: Ceres also gets num_threads (faster on large problems, results
  // no longer identical across thread counts; CeresThreads in core/parallel.h).
  bool deterministic = true;
  // Restarts: the schedule runs from the given cameras and then, up to
  // max_starts in all, from random ones (DrawRandomCameras(tracks, seed + k));
  // the result with the lowest final normalized cost is kept. The pOSE
  // optimum that leads bundle adjustment to the best known optimum is the
  // lowest one reached (measured on the trimmed dinosaur: every start that
  // ended at pOSE's lowest cost, 1.32763 px, went on to 1.114493, every other
  // did not), so with stop_when_repeated the restarts end as soon as the
  // lowest cost so far has been reached twice (to 1e-6).
  int max_starts = 1;
  std::uint64_t seed = 1;
  bool stop_when_repeated = true;
  // Called after every solve of the schedule (record k: after η_k; record 0
  // is the start), with the normalized reprojection cost in pixels.
  IterationCallback callback;

  bool Check(std::string* why) const;
};

struct PoseInitializationSummary : SolverSummary {
  // iterations: Levenberg–Marquardt iterations over the whole schedule (all starts)
  int starts = 0;      // how many starts ran
  int best_start = 0;  // the one kept (0: the given cameras)
  // history: of the start kept: its start, then one record per solve; cost: the pOSE
  // cost at its η.
  int tracks_without_point = 0;
  // Solves that could not start at the barrier of undetermined points and
  // ran with a ridge instead (pose_initialization.cc, SolvePoint).
  int ridge_solves = 0;

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// Gaussian entries in each frame's Hartley coordinates, in pixels: a random
// camera of the data's scale. The same seed gives the same cameras on every
// platform (mt19937_64 and psfm's own Box–Muller).
Cameras DrawRandomCameras(const Tracks& tracks, std::uint64_t seed);
// num_points homogeneous points with Gaussian entries, the same way.
Points4 DrawRandomPoints(int num_points, std::uint64_t seed);

// `cameras` (pixels, one per frame) is the start and receives the result;
// `points` receives one point per track. A non-finite start camera fails the
// run (draw a random one instead: the method does not need a good start).
PoseInitializationSummary RunPoseInitialization(const PoseInitializationOptions& options,
                                                const Tracks& tracks, Cameras* cameras,
                                                Points4* points);

}  // namespace psfm
