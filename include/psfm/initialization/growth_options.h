// How the missing-data initializations grow a first reconstruction by
// resection and intersection: a frame is resected once it sees enough placed
// points, the tracks it makes triangulable are triangulated, with sweeps over
// everything registered now and then. The incremental initialization exposes
// them (IncrementalInitializationOptions::growth, defaults below); the
// block-wise one sets its own (no robust resection, no checks: its blocks
// are already registered).
#pragma once

#include <limits>
#include <string>

namespace psfm {

struct GrowthOptions {
  // A frame is resected when it sees at least this many reconstructed points.
  int min_resection_points = 6;
  // RANSAC over 6-point samples around the linear resection, inliers within
  // resection_threshold_px (pixels); off = least squares on every point. The
  // threshold is generous on purpose: it is there to keep gross outliers out,
  // and the errors a drifting reconstruction accumulates on long sequences
  // (several pixels) must stay in.
  bool robust_resection = true;
  double resection_threshold_px = 16.0;
  // A track is triangulated during growth only when the linear system's
  // σ3/σ1 >= this (rays that nearly coincide are left for later views) and it
  // reprojects within max_triangulation_error_px in every registered view.
  double min_triangulation_conditioning = 1e-4;
  double max_triangulation_error_px = 8.0;
  // Polish every linear resection (on its inliers) and every linear
  // triangulation by a few Levenberg–Marquardt steps on its reprojection error
  // in pixels, the camera (or the point) alone: the algebraic DLT error weights
  // observations by their projective depths, the reprojection error does not.
  bool geometric_refinement = true;
  // After a frame is added, triangulate again the reconstructed points it sees
  // (from all their registered views; the old point is kept when the checks
  // above fail).
  bool retriangulate_seen = true;
  // After every this many added frames, one resection–intersection sweep over
  // everything registered: every frame re-resected, every point
  // re-triangulated. Bounds the drift of long sequences (and spreads the error
  // of closing a loop) at O(observations) a sweep; 0 = never.
  int sweep_interval = 5;
  // In sweeps (the final ones too), a triangulation drops (one at a time,
  // worst first, while more than two remain) the views farther than this from
  // the point (pixels); infinity = least squares on every view. Worth setting
  // (e.g. 16) on data with gross outliers: they then no longer pull the
  // points; on clean data it raises the least-squares cost of the start.
  double outlier_threshold_px = std::numeric_limits<double>::infinity();

  // prefix: how the refusal names the struct ("GrowthOptions::", or the
  // member path of the options that embed it).
  bool Check(std::string* why, const char* prefix = "GrowthOptions::") const;
};

}  // namespace psfm
