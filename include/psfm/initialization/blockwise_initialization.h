// Block-wise affine factorization with registration, the initialization of
// Mahamud et al. (2001, §5.3) for tracks with missing data:
//
//  1. the tracks are sorted so that those appearing early and disappearing
//     quickly come first (by first frame, then last frame);
//  2. the sorted tracks are cut into consecutive blocks of block_size tracks,
//     consecutive blocks sharing `overlap` tracks;
//  3. in each block the largest complete rectangle is found: a set of frames
//     and of the block's tracks all seen in all of them (frames x tracks
//     largest, at least min_frames_per_block x min_tracks_per_block);
//  4. each rectangle gets the rank-4 Tomasi–Kanade factorization with unit
//     projective depths, in Hartley-normalized coordinates (as
//     factorization/affine_factorization.h does for complete data);
//  5. the block reconstructions are registered to each other by 4x4
//     projective transforms through the tracks they share, starting from the
//     largest rectangle and taking next the block sharing the most tracks with
//     what is placed (the paper registers consecutive blocks by affine
//     transforms of their common points; see BlockRegistration);
//  6. cameras of frames no rectangle covers are resected, points no rectangle
//     covers triangulated (alternating until nothing more can be reached), and
//     finally every camera is re-resected from the points and every point
//     re-triangulated from the cameras (final_sweeps).
//
// Cameras are returned in pixels. Unit depths are an affine approximation:
// the result is a start for the bilinear method or bundle adjustment, not an
// estimate. docs/initialization.md measures it against the incremental
// initializer.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

enum class BlockRegistration {
  // G = H^-1 minimizing the algebraic reprojection error of the placed points
  // in the block's cameras (x ~ M_i G X_j, linear in G): a resection of the
  // block's cameras as one rigid set. The default: it weighs the common
  // points by how well the images determine them.
  kReprojection,
  // H minimizing the algebraic distance between the block's points and the
  // placed ones in P^3 (X_global ~ H X_block): the paper's point-to-point
  // registration, made projective. Poorly determined block points (short
  // baselines) then weigh as much as the others.
  kPointDistance,
};

struct BlockwiseInitializationOptions {
  // Tracks per block and tracks shared by consecutive blocks (the paper: 30
  // and 5 with affine registration on WILSHIRE, 100 and at least 50 on the
  // teddy bear; a projective registration needs more common points).
  int block_size = 100;
  int overlap = 50;
  // The complete rectangle of a block must span at least this many frames and
  // tracks; blocks without one are skipped (their tracks are triangulated).
  int min_frames_per_block = 3;
  int min_tracks_per_block = 10;
  // A block is registered when it shares at least this many tracks with the
  // points already placed (a 4x4 homography needs 5). The shared tracks are
  // its rectangle's and any other seen in >= 2 of its frames (triangulated in
  // its cameras), so that consecutive blocks overlap even when their
  // rectangles keep different tracks.
  int min_registration_tracks = 8;
  BlockRegistration registration = BlockRegistration::kReprojection;
  // With at most this many frames the rectangle is the largest over every
  // subset of frames; with more, over every contiguous range of frames (then
  // extended by any other frame that sees all its tracks). At most 20.
  int max_exhaustive_frames = 16;
  // Beyond the paper: this many iterations of the convergent projective
  // factorization (Mahamud Table III, factorization/projective_factorization.h)
  // on each rectangle after its unit-depth start, kept when they lower the
  // rectangle's reprojection error. 0 = the paper's affine blocks.
  int block_projective_iterations = 0;
  // Polish every linear resection and triangulation after the blocks by a few
  // Levenberg–Marquardt steps on its reprojection error (pixels).
  bool geometric_refinement = true;
  // Resection–intersection sweeps at the end (every frame re-resected from the
  // points, every track re-triangulated from the cameras); 0 = none, which
  // leaves the registered block cameras and points as they are.
  int final_sweeps = 1;

  bool Check(std::string* why) const;
};

struct BlockwiseBlock {
  int first_sorted = 0;              // position of its first track in the sorted order
  int num_tracks = 0;                // tracks in the block
  std::vector<FrameIndex> rectangle_frames;  // the complete rectangle (empty: none)
  std::vector<TrackIndex> rectangle_tracks;
  // σ5/σ4 of the rectangle's normalized data matrix: how far it is from the
  // rank-4 (unit-depth) model.
  double singular_value_ratio = std::numeric_limits<double>::quiet_NaN();
  bool registered = false;
  int registration_tracks = 0;  // common points the homography was estimated from
  // Median over the common points of their reprojection error (pixels) in the
  // block's own cameras after registration: how well the blocks agree.
  double registration_error_px = std::numeric_limits<double>::quiet_NaN();
  std::string note;  // why the block was not used, when it was not
};

struct BlockwiseInitializationSummary : SolverSummary {
  // termination: kClosedForm on success

  std::vector<BlockwiseBlock> blocks;
  int registered_blocks = 0;
  int reference_block = -1;  // the block whose frame the others are registered to
  int factorized_frames = 0;    // frames with a camera from a registered block
  int resected_frames = 0;      // frames reached by resection afterwards
  int factorized_tracks = 0;    // tracks with a point from a registered block
  int triangulated_tracks = 0;  // tracks with a point in the result
  int failed_tracks = 0;        // NaN columns in the points
  std::vector<TrackIndex> failed_track_indices;
  std::vector<FrameIndex> unregistered_frames;  // no camera: the result is not usable

  // history: one record, the result (pixels)

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// cameras: one per frame, pixels; points: one column per track (NaN for tracks
// that could not be placed, listed in the summary). On failure the outputs
// hold what was reached (NaN cameras for frames without one), or are empty
// when nothing was.
BlockwiseInitializationSummary RunBlockwiseInitialization(
    const BlockwiseInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points);

}  // namespace psfm
