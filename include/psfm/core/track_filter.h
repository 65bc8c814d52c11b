// The track filtering of Mahamud §5.4: trackers lose accuracy at the end of a
// track (the feature drifts before it is dropped), so the last k observations
// of every track can be removed, and tracks shorter than a minimum dropped.
#pragma once

#include <cstdint>
#include <string>

#include "psfm/core/tracks.h"

namespace psfm {

struct TrackFilterOptions {
  int min_track_length = 2;        // after dropping
  int drop_last_observations = 0;  // per track, the latest frames

  bool Check(std::string* why) const;
};

struct TrackFilterSummary {
  std::int64_t dropped_observations = 0;
  std::int64_t dropped_tracks = 0;
  std::string BriefReport() const;
};

// Labels and frame infos follow the kept tracks.
Tracks FilterTracks(const Tracks& tracks, const TrackFilterOptions& options,
                    TrackFilterSummary* summary = nullptr);

}  // namespace psfm
