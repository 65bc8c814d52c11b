// Image sequence → point tracks, the front end Mahamud et al. built their
// largest experiment from (§5.4, KLT tracks of a teddy bear).
//
// Per frame: Shi–Tomasi corners, followed by pyramidal Lucas–Kanade into the
// next frame; a step is kept when tracking back lands within
// forward_backward_px of where it started (forward–backward consistency) and
// when it agrees with the fundamental matrix RANSAC fits to all of the frame
// pair's steps; lost features are replaced by new detections away from the
// live ones, so that about max_features stay alive.
//
// Wide baselines (a turntable moves its object ~10° a frame, tens of pixels):
// plain LK loses most features there, because its linearization only reaches
// a few pixels per pyramid level. With `guide = kSift` (the default) SIFT
// descriptors are matched between the two frames (ratio test, then RANSAC on
// the fundamental matrix), and each feature's LK search starts from its
// position moved by the median motion of the matches around it. The
// descriptors only predict: every observation is still LK's, sub-pixel and
// consistent along the track, and still passes both checks. (The other use,
// linking a lost track to a SIFT keypoint, would splice a different image
// point into it.)
//
// Then Mahamud's filter (§5.4; its two numbers adapted to the sequence by
// default, TrackerOptions::kAuto): the last drop_last observations of every
// track that was lost are dropped (KLT drifts before it loses a feature; a
// track still followed in the last frame was not lost, and keeps its end, or
// the last frame would lose every observation), then tracks shorter than
// min_track_length.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/tracking/image_sequence.h"

namespace psfm::tracking {

enum class MotionGuide { kNone, kSift };
// "none", "sift".
const char* ToString(MotionGuide guide);
bool ParseMotionGuide(const std::string& name, MotionGuide* guide);

// kAffine: every LK step is refined by aligning the track's first patch to
// the frame (affine warp, gain and bias; tracking/patch_alignment.h), so that
// step errors do not add up along the track. A refinement that moves the
// step by more than refine_max_shift_px or correlates below
// refine_min_correlation is not taken: the step stays LK's, and the track
// starts over from a patch of this frame.
enum class Refinement { kNone, kAffine };
// "none", "affine".
const char* ToString(Refinement refinement);
bool ParseRefinement(const std::string& name, Refinement* refinement);

struct TrackerOptions {
  int max_features = 1000;        // kept alive per frame (the paper kept about 1000)
  double quality_level = 0.01;    // Shi–Tomasi: corners above this fraction of the frame's best
  double min_distance_px = 8.0;   // between features (detection and re-detection)
  int block_size = 5;             // Shi–Tomasi's window
  // Lucas–Kanade's window (odd). Small: a translation-only window on a
  // turning surface errs by a bias that grows with its size and repeats at
  // every step (drift that looks like a change of the cameras' motion). On the
  // dinosaur, against Oxford's cameras: 0.13 px/frame of vertical drift at
  // 11 px against 0.20 at 21 and 0.30 at 31, and the part of it common to all
  // tracks 8 times smaller than at 21 (docs/tracking.md, "Window size").
  int window_px = 11;
  int pyramid_levels = 3;         // LK pyramid levels above the image
  double forward_backward_px = 0.5;
  double ransac_threshold_px = 1.0;  // distance to the epipolar line
  double ransac_confidence = 0.999;
  int border_px = 4;              // features closer to the image border are lost
  MotionGuide guide = MotionGuide::kSift;
  double guide_ratio = 0.75;      // Lowe's ratio test
  double guide_radius_px = 60.0;  // matches within this distance predict a feature's motion
  // Beyond this in-plane rotation (or a zoom beyond 0.8–1.25) between two
  // frames, fitted to the matches, LK runs on the frame warped back.
  double max_unaligned_rotation_deg = 20.0;
  // Not the default yet: the refined tracks are more accurate by every direct
  // measure, yet the dinosaur and templeRing reconstruct farther from their
  // true cameras from them (docs/tracking.md).
  Refinement refine = Refinement::kNone;
  double refine_max_shift_px = 1.0;
  double refine_min_correlation = 0.9;
  // §5.4's filter: drop the last drop_last observations of every lost track,
  // then tracks shorter than min_track_length. The paper's 10 and 5 are for
  // video, where a feature lives tens of frames; on a wide-baseline sequence
  // (the dinosaur's 10° a frame) they drop nearly everything. kAuto scales
  // both to the sequence's median raw track length L (tracks of 2 frames or
  // more, before the filter): min_track_length = clamp(L / 2, 3, 10),
  // drop_last = clamp(L / 8, 0, 5) (integer division): the paper's values
  // from L = 40, 3 and 0 for L < 8 (docs/tracking.md has the measurements).
  static constexpr int kAuto = -1;
  int min_track_length = kAuto;   // >= 1, or kAuto
  int drop_last = kAuto;          // >= 0, or kAuto

  // After each frame: (frames done, features alive); false stops tracking,
  // which keeps what was tracked so far (Ctrl-C).
  std::function<bool(int frames_done, int alive)> progress;

  bool Check(std::string* why) const;
};

struct TrackerSummary {
  int frames = 0;
  int width = 0, height = 0;
  bool stopped = false;  // by the progress callback
  // Tracking.
  std::int64_t features_detected = 0;  // tracks started by Shi–Tomasi detection
  std::int64_t steps_tracked = 0;      // frame-to-frame steps kept
  std::int64_t steps_guided = 0;       // of which the descriptors predicted
  std::int64_t lost_by_lk = 0;         // LK found no match, or the feature left the image
  std::int64_t lost_forward_backward = 0;
  std::int64_t lost_ransac = 0;
  std::int64_t descriptor_matches = 0;  // SIFT matches kept by RANSAC, over all frame pairs
  std::int64_t tracks_seeded = 0;  // started from a SIFT match where no live feature was
  std::int64_t steps_refined = 0;  // steps moved by the affine alignment to the first patch
  std::int64_t steps_reanchored = 0;  // refinement refused: LK's step kept, a new patch taken
  int frames_aligned = 0;  // tracked against the frame warped back (a large rotation or zoom)
  // Filtering: the values used (kAuto's choice, or as given) and the median
  // raw track length kAuto chose them from.
  int min_track_length = 0;
  int drop_last = 0;
  double median_raw_track_length = 0.0;
  bool filter_chosen = false;  // by kAuto
  std::int64_t observations_dropped_at_end = 0;
  std::int64_t tracks_too_short = 0;
  std::int64_t tracks_kept = 0;
  std::int64_t observations_kept = 0;
  double mean_track_length = 0.0;  // of the kept tracks
  int longest_track = 0;
  double time_s = 0.0;

  // A few lines: what was kept and why the rest was dropped.
  std::string Report() const;
};

// Tracks of every frame of `sequence` (its frames in order, frame infos with
// the file names and image size). Errors: options failing Check (UsageError,
// thrown), a frame that cannot be read (the sequence's status), fewer than
// 2 frames (InvalidInput). No track surviving the filter is not an error: the
// result is empty and the summary says why.
Result<Tracks> TrackSequence(ImageSequence* sequence, const TrackerOptions& options,
                             TrackerSummary* summary);

}  // namespace psfm::tracking

namespace psfm {
PSFM_ENUM_NAMES(tracking::Refinement, {tracking::Refinement::kAffine, "affine"},
                {tracking::Refinement::kNone, "none"});
PSFM_ENUM_NAMES(tracking::MotionGuide, {tracking::MotionGuide::kSift, "sift"},
                {tracking::MotionGuide::kNone, "none"});
}  // namespace psfm
