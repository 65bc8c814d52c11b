// Incremental projective reconstruction for tracks with missing data: a
// starting reconstruction for the bilinear method (Mahamud et al. 2001, Table
// IV) and for bundle adjustment, in the manner of sequential structure from
// motion, but projective throughout (no calibration):
//
//  1. the initial pair of frames is chosen by parallax, not only by the number
//     of shared tracks (a sequence can begin with repeated frames, zero
//     baseline): among the pairs sharing the most tracks (and, if asked, wide
//     pairs spread over the sequence), each gets a
//     fundamental matrix by RANSAC over 8-point samples (Sampson distance in
//     pixels) and a homography by RANSAC over 4-point samples on the F
//     inliers; the score is the number of F inliers the best homography does
//     not explain (parallax_tracks);
//  2. canonic cameras P1 = [I | 0], P2 = [[e2]x F | e2] (F of the
//     Hartley-normalized coordinates) and linear triangulation of the shared
//     tracks;
//  3. repeatedly the frame seeing the most reconstructed points is resected
//     (linear DLT, by default inside RANSAC over 6-point samples), the tracks
//     it makes visible in >= 2 registered frames are triangulated when well
//     conditioned and consistent with every view, and the points it sees are
//     triangulated again with it; beyond the textbook loop, every linear
//     estimate is polished on its own reprojection error, and every few frames
//     one resection–intersection sweep re-estimates everything (the drift of
//     long sequences otherwise grows without bound);
//  4. every frame is resected once more from all the points, and every track
//     triangulated once more from all its views.
//
// Coordinates are Hartley-normalized per frame inside; cameras are returned in
// pixels. Deterministic: the same input and seed give bit-identical output.
// docs/initialization.md describes the choices and measures the results.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/initialization/growth_options.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct IncrementalInitializationOptions {
  // --- the initial pair
  // Pairs sharing fewer tracks are not considered.
  int min_pair_tracks = 16;
  // The pairs scored (each score is two RANSACs): the max_pair_candidates
  // pairs sharing the most tracks (ties to the lower frames), and the widest
  // partner (WidestPartner, core/frame_pairs.h) of each of
  // spread_pair_candidates frames spread over the sequence: on a video the
  // first are all neighbours. The sequential initialization's segments use 4
  // of each; 0 spread by default, which keeps the start the shared sets were
  // measured with (with 40, Blender's backyard started at 1.368 px instead of
  // 1.196 and ended in a worse optimum, 1.2093 px against 1.1371).
  int max_pair_candidates = 40;
  int spread_pair_candidates = 0;
  // F inliers: Sampson distance (first-order geometric distance, both images
  // together) below this, in pixels.
  double epipolar_threshold_px = 3.0;
  // A correspondence is explained by a homography when its transfer error
  // |x2 - H x1| is below this, in pixels.
  double homography_threshold_px = 3.0;
  // Below this many parallax tracks in every candidate the pair with the most
  // parallax (median homography residual) is used anyway, with a
  // `low_parallax` warning.
  int min_parallax_tracks = 8;

  // --- RANSAC (pair, resection): adaptive number of samples for this
  // confidence, between the two bounds (the homography of a pair's score at
  // most 200).
  int ransac_max_iterations = 1000;
  int ransac_min_iterations = 20;
  double ransac_confidence = 0.999;
  std::uint64_t seed = 1;

  // --- growth: resection and triangulation of the frames and tracks the
  // initial pair does not cover (growth_options.h).
  GrowthOptions growth;
  // Sweeps once every frame is registered (the final re-resection of every
  // frame and re-triangulation of every track); 0 = none.
  int final_sweeps = 1;

  // Called after the initial pair and after every frame added, with the
  // cameras in pixels (NaN for frames not registered yet), the points (NaN
  // columns for tracks not triangulated yet) and which frames are registered:
  // the place for a few iterations of the bilinear method or of bundle
  // adjustment between additions. It may change cameras of registered frames
  // and points (a point set to NaN is triangulated again by a later addition
  // or sweep), not the sizes. Empty by default.
  std::function<void(Cameras* cameras, Points4* points, const std::vector<char>& frame_registered)>
      refine;

  bool Check(std::string* why) const;
};

struct IncrementalInitializationSummary : SolverSummary {
  // termination: kClosedForm on success

  // The initial pair (-1 when none was found) and what made it win.
  FrameIndex first_frame = -1;
  FrameIndex second_frame = -1;
  int pair_shared_tracks = 0;
  int pair_inliers = 0;           // F inliers
  int pair_parallax_tracks = 0;   // F inliers the best homography does not explain
  double pair_homography_median_px = 0.0;  // median homography residual of the F inliers
  int pairs_evaluated = 0;

  // Frames in the order they got a camera (the pair first).
  std::vector<FrameIndex> registration_order;
  int registered_frames = 0;
  // Frames that could not be resected (the result is then not usable).
  std::vector<FrameIndex> unregistered_frames;
  int triangulated_tracks = 0;               // tracks with a point
  int failed_tracks = 0;                     // NaN columns in the points
  std::vector<TrackIndex> failed_track_indices;
  int rejected_triangulations = 0;   // growth attempts refused (retried with more views)
  int sweeps = 0;                    // resection–intersection sweeps during the growth
  int resection_outliers = 0;        // points left out by robust resection in the final pass

  // history: one record, the result (pixels)

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// cameras: one per frame, pixels; points: one column per track (NaN for tracks
// that could not be placed, listed in the summary). On failure the outputs
// hold what was reached (NaN cameras for frames without one), or are empty
// when nothing was.
IncrementalInitializationSummary RunIncrementalInitialization(
    const IncrementalInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points);

}  // namespace psfm
