#include "psfm/core/track_filter.h"

#include "psfm/core/check.h"

namespace psfm {

bool TrackFilterOptions::Check(std::string* why) const {
  if (min_track_length < 1 || drop_last_observations < 0) {
    if (why) *why = "TrackFilterOptions: min_track_length >= 1 and drop_last_observations >= 0";
    return false;
  }
  return true;
}

std::string TrackFilterSummary::BriefReport() const {
  return "track filter dropped " + std::to_string(dropped_observations) + " observations and " +
         std::to_string(dropped_tracks) + " tracks";
}

Tracks FilterTracks(const Tracks& tracks, const TrackFilterOptions& options,
                    TrackFilterSummary* summary) {
  CheckOptions(__func__, options);
  TrackFilterSummary local;
  std::vector<Observation> kept;
  std::vector<std::int64_t> labels;
  kept.reserve(static_cast<std::size_t>(tracks.num_observations()));
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);  // sorted by frame
    const int keep = std::max(0, static_cast<int>(obs.size()) - options.drop_last_observations);
    if (keep < options.min_track_length) {
      local.dropped_observations += static_cast<std::int64_t>(obs.size());
      ++local.dropped_tracks;
      continue;
    }
    local.dropped_observations += static_cast<std::int64_t>(obs.size()) - keep;
    for (int k = 0; k < keep; ++k) {
      Observation o = tracks.observation(obs[k]);
      o.track = static_cast<TrackIndex>(labels.size());
      kept.push_back(o);
    }
    labels.push_back(tracks.track_label(t));
  }
  Tracks out(tracks.num_frames(), static_cast<int>(labels.size()), std::move(kept));
  out.set_frame_infos(tracks.frame_infos());
  out.set_track_labels(std::move(labels));
  if (summary) *summary = local;
  return out;
}

}  // namespace psfm
