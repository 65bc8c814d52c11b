// From what a file says to Tracks a solver can trust, with a summary of
// everything that was done on the way. Nothing is dropped silently: every
// dropped or flagged item is counted, and the first few are named with their
// file and line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"

namespace psfm {

struct ValidationOptions {
  // What to do with an observation whose x or y is NaN or ±Inf (formats with a
  // missing marker never produce one for a missing entry) and with a second
  // observation of the same (frame, track). kReject fails validation, naming
  // the first offender; kDrop removes it (both observations of a duplicate
  // pair: neither can be trusted) and counts it.
  enum class Policy { kReject, kDrop };
  Policy nonfinite = Policy::kReject;
  Policy duplicates = Policy::kReject;

  // Tracks seen in fewer frames carry no information and are dropped.
  int min_track_length = 2;
  // Frames seeing fewer tracks cannot be resected (6 points for a 3x4 camera):
  // they are flagged, and dropped (with the tracks that fall short as a result)
  // if drop_weak_frames is set.
  int min_points_per_frame = 6;
  bool drop_weak_frames = false;
  // How many individual items the summary names before it only counts.
  int max_listed = 10;

  bool Check(std::string* why) const;
};

struct ValidationSummary {
  std::int64_t input_frames = 0;
  std::int64_t input_tracks = 0;
  std::int64_t input_observations = 0;

  std::int64_t nonfinite_observations = 0;  // dropped under Policy::kDrop
  std::int64_t duplicate_observations = 0;  // dropped under Policy::kDrop
  std::int64_t dropped_tracks = 0;          // shorter than min_track_length
  std::int64_t dropped_frames = 0;          // weak frames, when drop_weak_frames
  std::vector<std::int64_t> dropped_frame_labels;  // their labels, in order
  std::vector<std::string> dropped_frame_names;    // their image names ("" = none), in order
  std::int64_t dropped_observations = 0;    // everything removed, for any reason

  // Frames (indices of the output) with fewer than min_points_per_frame points.
  std::vector<FrameIndex> weak_frames;
  // The reader's own counts (RawTracks::reader_counts), passed on.
  std::vector<std::pair<std::string, std::int64_t>> reader_counts;
  // "house.txt:14: duplicate observation of track 7 in frame 2 (first at line 9)", …
  std::vector<std::string> notes;

  std::string BriefReport() const;
};

// Fails (InvalidInput, naming file:line) on rejected observations, on
// observations outside the declared frames, and when nothing is left.
Result<Tracks> ValidateTracks(const RawTracks& raw, const ValidationOptions& options,
                              ValidationSummary* summary);

// Ground-truth points in the order of `tracks` (3 x num_tracks; NaN columns for
// tracks the ground truth does not cover).
Points3 GroundTruthPointsFor(const Tracks& tracks, const GroundTruth& truth);
// Ground-truth cameras of the frames that survived validation (by frame label);
// empty when the input has none.
Cameras GroundTruthCamerasFor(const Tracks& tracks, const RawTracks& raw);

}  // namespace psfm
