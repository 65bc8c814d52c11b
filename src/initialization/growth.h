// The resection–intersection growth of the missing-data initializers: from a
// first reconstruction, the frames and tracks it does not cover are reached by
// resecting frames from the placed points and triangulating the tracks they
// make triangulable; then the final re-resection / re-triangulation pass, and
// the small Levenberg–Marquardt polish of a single camera or point. Works on
// Hartley-normalized tracks; thresholds in pixels, converted per frame.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "initialization_internal.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/geometry/normalization.h"
#include "psfm/initialization/growth_options.h"

namespace psfm::initialization_internal {

using RefineCallback =
    std::function<void(Cameras* cameras, Points4* points, const std::vector<char>& registered)>;

// One growth: the user's options (or the block-wise initialization's), the
// RANSAC settings of the robust resections and the seed of their samples
// (the initialization's own), and the callback between additions.
struct GrowthRun {
  GrowthOptions options;
  int ransac_max_iterations = 1000;
  int ransac_min_iterations = 20;
  double ransac_confidence = 0.999;
  std::uint64_t seed = 0;
  // Called (cameras in pixels, NaN for frames without one; points, NaN for
  // tracks without one) after the first triangulation and after every frame
  // the growth adds.
  RefineCallback refine;
};

struct GrowthReport {
  std::vector<FrameIndex> added_frames;  // resected by the growth, in order
  int triangulated_tracks = 0;           // placed by the growth
  int rejected_triangulations = 0;       // attempts refused by the checks (retried later)
  int failed_resections = 0;             // attempts that failed (retried with more points)
  int sweeps = 0;
};

// Resection–intersection growth on normalized tracks. cameras (normalized
// coordinates; non-finite = frame not registered) and points (non-finite
// column = track not placed) are completed in place: first every unplaced
// track seen by >= 2 registered frames is triangulated; then, repeatedly, the
// unregistered frame seeing the most placed points (>= min_resection_points;
// ties: the lower index) is resected and the tracks it makes triangulable are
// triangulated, until no frame can be added.
GrowthReport Grow(const Tracks& normalized, const HartleyNormalization& normalization,
                  const GrowthRun& run, Cameras* cameras, Points4* points);

// Resects frame f from the placed points it sees (robustly or not, as the
// options say; polished when options.geometric_refinement). With a finite `current`
// camera and robust resection, the inliers are first taken from it (no
// sampling) when they are at least half the points. *inliers gets the number
// of points kept.
Result<Mat34> ResectFrame(const Tracks& normalized, FrameIndex f, const Points4& points,
                          double pixel_scale, const GrowthRun& run, Sampler* sampler,
                          int* inliers, const Mat34* current = nullptr);

// Triangulates track t from its registered views: linear, polished when
// options.geometric_refinement (also from `previous`, if finite, keeping the better),
// views beyond options.outlier_threshold_px dropped when drop_outliers. False
// when fewer than 2 views or degenerate.
bool TriangulateTrack(const Tracks& normalized, TrackIndex t, const Cameras& cameras,
                      const std::vector<char>& registered, const std::vector<double>& scales,
                      const GrowthRun& run, bool drop_outliers, Vec4* X,
                      double* conditioning, double* max_error_px,
                      const Vec4* previous = nullptr);

// Levenberg–Marquardt on Σ |w_i (π(M_i X) − x_i)|² over X (unit norm kept),
// or over M for fixed points; a few iterations, only improvements kept.
void RefinePoint(const std::vector<const Mat34*>& cameras, const std::vector<Vec2>& image_points,
                 const std::vector<double>& weights, Vec4* X);
void RefineCamera(const std::vector<Vec4>& points, const std::vector<Vec2>& image_points,
                  double weight, Mat34* M);

struct FinalPassReport {
  int resection_outliers = 0;              // points left out of robust re-resections
  std::vector<FrameIndex> kept_cameras;    // re-resection failed: the camera was kept
  std::vector<TrackIndex> failed_tracks;   // could not be triangulated
};

// Re-resects every registered frame from every placed point it sees, then
// re-triangulates every track from all its registered views (no checks but
// degeneracy; outlier views dropped as the options say). Tracks that cannot
// be triangulated keep their point when keep_failed, else become NaN columns.
FinalPassReport ResectAndTriangulateAll(const Tracks& normalized,
                                        const HartleyNormalization& normalization,
                                        const GrowthRun& run, Cameras* cameras,
                                        Points4* points, bool keep_failed = false);

// Triangulates every track from its registered views without checks; NaN
// columns (listed in *failed) for tracks with < 2 views or degenerate ones.
void TriangulateAll(const Tracks& normalized, const Cameras& cameras, Points4* points,
                    std::vector<TrackIndex>* failed);

}  // namespace psfm::initialization_internal
