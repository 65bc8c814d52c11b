// Gross outliers among the observations — wrong matches, tracks that jumped to
// another feature — found from the residuals of a reconstruction fitted with a
// robust loss: an observation is an outlier when its reprojection error exceeds
// a threshold, by default a multiple of the noise level estimated robustly from
// the errors themselves. ReconstructionOptions::outliers runs this between
// bundle adjustments (docs/outliers.md).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct OutlierOptions {
  // Whether Reconstruct removes outliers at all (off: every observation is
  // kept, as the input gave it).
  bool remove = false;
  // A fixed threshold in pixels of reprojection error; 0 = automatic:
  // max(min_threshold_px, sigma_multiple · σ), σ the noise per coordinate
  // estimated as median error / sqrt(2 ln 2) (the median of a 2D gaussian
  // error's norm). 4 σ keeps 99.97 % of gaussian inliers (χ² with 2 degrees).
  double threshold_px = 0.0;
  double sigma_multiple = 4.0;
  double min_threshold_px = 1.0;
  // Detection and refinement alternate until nothing more is found, at most
  // this many times.
  int max_rounds = 3;
  // A frame keeps at least this many observations (a camera needs 6 points):
  // when removing would leave fewer, its outliers are kept, with a warning.
  int min_frame_observations = 6;
  // How many removed observations the summary names before it only counts.
  int max_listed = 10;

  bool Check(std::string* why) const;
};

struct OutlierDetection {
  double sigma_px = 0.0;      // the robust noise estimate (0 when a fixed threshold)
  double threshold_px = 0.0;  // what was used
  // Indices into tracks.observations() whose error exceeds the threshold, or
  // whose projection is not finite; ascending. Tracks without a point (NaN
  // column) are not judged.
  std::vector<std::int64_t> observations;
  std::vector<double> errors_px;  // of `observations`, in the same order (+inf: not finite)
  // Frames whose outliers were kept: removing them would have left fewer than
  // min_frame_observations.
  std::vector<FrameIndex> frames_kept;
};

OutlierDetection DetectOutliers(const OutlierOptions& options, const Tracks& tracks,
                                const Cameras& cameras, const Points4& points);

// A track most of whose observations `detection` flags may still hold a
// consistent majority the fitted point missed: a track that jumped to another
// feature pulls its point between the two, far from both. Each such track (3
// observations or more) is triangulated again from the pair of its views that
// most of its observations agree with (within detection.threshold_px), then
// linearly from those; the new point replaces the old one when more
// observations agree with it. Returns how many points were replaced; detect
// again afterwards.
int RetriangulateDisputedTracks(const Tracks& tracks, const Cameras& cameras,
                                const OutlierDetection& detection, Points4* points);

// A copy of `tracks` without the observations at `*indices`, and without the
// last observation of any track left with one, whose index is added to
// `*indices` (which comes back sorted and unique): the numbering of frames and
// tracks, labels and frame infos are unchanged.
Tracks RemoveObservations(const Tracks& tracks, std::vector<std::int64_t>* indices);

// What ReconstructionOptions::outliers did (report.json "outliers").
struct OutlierSummary {
  int rounds = 0;             // detections that removed something
  double sigma_px = 0.0;      // of the first detection
  double threshold_px = 0.0;  // of the first detection
  std::int64_t observations_removed = 0;   // judged outliers
  std::int64_t observations_orphaned = 0;  // the one left of a track, removed with it
  std::int64_t tracks_affected = 0;        // tracks that lost an observation
  std::int64_t tracks_removed = 0;         // tracks left with none (their point is NaN)
  std::vector<FrameIndex> frames_kept;     // frames whose outliers had to stay
  // The first max_listed removals: "frame 3, track 17 (label 17): 41.2 px".
  std::vector<std::string> listed;
};

}  // namespace psfm
