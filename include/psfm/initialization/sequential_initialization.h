// Sequential (divide-and-merge) projective reconstruction for video-length
// sequences: ordered frames, small motion between them, tracks that live for a
// short stretch of the sequence, possibly a loop. Linear in the sequence where
// the incremental initialization's sweeps are O(observations · frames):
//
//  1. the frames are cut into consecutive segments of about the tracks' median
//     length (segment_frames), each reconstructed on its own by the
//     incremental initialization (its initial pair by parallax within the
//     segment) and adjusted by a few bundle adjustment iterations;
//  2. neighbouring blocks are merged pairwise, level by level (a balanced
//     binary tree: each merge registers two blocks through all the tracks
//     they share, so that a registration error does not pass down a chain of
//     thousands of frames): the later block is brought
//     into the earlier one's projective frame by the 4 × 4 transform G that
//     makes its points project onto the earlier block's images of the tracks
//     they share (x ~ P_a G X_b, linear, Hartley-conditioned, from the tracks
//     seen at least 4 times on both sides); points seen by both are chosen by
//     their reprojection error over the merged views, tracks that only the
//     merged block sees twice are triangulated, and the merged block is
//     adjusted by merge_iterations iterations (none by default);
//  3. the last merge joins the two halves of the sequence: the tracks of a loop
//     (seen at its end and again at its start) register and adjust there.
//
// The blocks of a level are independent: they run on num_threads threads, and
// the result is the same for any number (each block's work is sequential and
// the merge order fixed). docs/sequences.md gives the choices and the costs.
#pragma once

#include <string>
#include <vector>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/initialization/incremental_initialization.h"

namespace psfm {

struct SequentialInitializationOptions {
  // Frames per leaf segment; 0 = from the data: the tracks' median length
  // (observations per track, counting tracks seen twice), clamped to
  // [min_segment_frames, max_segment_frames]. Longer leaves grow their cheap
  // start over more frames by resection alone: on the dense 3000-frame video
  // (tracks of 60) 20-frame leaves took 15.5 s to the optimum, 30-frame ones
  // 18.2 s, 60-frame ones 28.3 s; on the 1000-frame ring 40 and 60 frames
  // started far worse than 20 (docs/sequences.md). A segment the incremental
  // initialization cannot reconstruct (too little parallax, too few tracks)
  // takes in the next one, up to max_enlarged_segment_frames frames.
  int segment_frames = 0;
  int min_segment_frames = 8;
  int max_segment_frames = 20;
  int max_enlarged_segment_frames = 256;
  // Bundle adjustment iterations on each leaf and after each merge (the last
  // merge is the whole sequence: its adjustment is left to the caller's bundle
  // adjustment stage when final_iterations = 0). No merge adjustment by
  // default: on the 100-, 300- and 1000-frame rings it cost more than it saved
  // (docs/sequences.md).
  int segment_iterations = 8;
  int merge_iterations = 0;
  int final_iterations = 0;
  // Embedded point iterations (BundleAdjustmentOptions) of every adjustment on
  // the sequential route: the segments', the merges' and, through
  // Reconstruct, the final one.
  int point_iterations = 2;
  // Two neighbouring blocks are registered through at least this many shared
  // tracks (placed in both); fewer and the sequence is (nearly) disconnected
  // there: the initialization fails, naming the frames.
  int min_shared_tracks = 12;
  // The leaves' incremental initialization (its initial pair among fewer
  // candidates, no sweeps by default: bundle adjustment follows).
  IncrementalInitializationOptions segment;
  // A leaf whose bundle adjustment does not converge within
  // segment_iterations (or whose `segment` initialization fails) is
  // reconstructed again with these, the full incremental initialization by
  // default, and the better fit kept. On a 1000-frame ring 5 of 50 leaves
  // needed it, one starting at 110 px (docs/sequences.md).
  IncrementalInitializationOptions segment_retry;
  int num_threads = 1;

  SequentialInitializationOptions();
  bool Check(std::string* why) const;
};

// Whether `tracks` look like an ordered video sequence that the sequential
// initialization is made for: at least 100 frames and 4 leaf segments' worth, and
// tracks that live for a short stretch of it (their median frame span, last −
// first + 1, at most a quarter of the frames). *why describes the decision.
bool LooksLikeVideoSequence(const Tracks& tracks, std::string* why = nullptr);

// The segment length the options give for these tracks (segment_frames, or
// from the tracks' median length).
int SequentialSegmentFrames(const SequentialInitializationOptions& options, const Tracks& tracks);

struct SequentialInitializationSummary : SolverSummary {
  // termination: kClosedForm on success
  int segment_frames = 0;  // as used
  int segments = 0;        // leaves reconstructed
  int enlarged_segments = 0;  // leaves that had to take in the next one
  int retried_segments = 0;   // leaves reconstructed again with segment_retry
  int merges = 0;
  int levels = 0;
  int failed_tracks = 0;  // tracks seen twice left without a point
  int ba_iterations = 0;  // bundle adjustment iterations, leaves and merges
  // Seconds spent, by step (summed over blocks: with threads, more than the
  // wall time).
  double segment_init_s = 0.0, segment_ba_s = 0.0, merge_s = 0.0, merge_ba_s = 0.0;
  // history: one record, the result (pixels)

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// cameras: one per frame, pixels; points: one column per track (NaN for tracks
// seen fewer than twice or not placed). On failure the outputs are empty.
SequentialInitializationSummary RunSequentialInitialization(
    const SequentialInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points);

}  // namespace psfm
