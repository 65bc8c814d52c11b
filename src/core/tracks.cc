#include "psfm/core/tracks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "psfm/core/check.h"

namespace psfm {

Tracks::Tracks(int num_frames, int num_tracks, std::vector<Observation> observations)
    : obs_(std::move(observations)) {
  PSFM_CHECK(num_frames >= 0 && num_tracks >= 0);
  PSFM_CHECK_MSG(obs_.size() < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()),
                 "more than 2^31 observations");
  // Counting sort by frame, then by track within each frame: O(p + F + N) and
  // stable, which the solvers' determinism relies on.
  std::vector<std::int32_t> track_count(num_tracks + 1, 0);
  std::vector<std::int32_t> frame_count(num_frames + 1, 0);
  for (const Observation& o : obs_) {
    PSFM_CHECK_MSG(o.frame >= 0 && o.frame < num_frames && o.track >= 0 && o.track < num_tracks,
                   "observation (frame " << o.frame << ", track " << o.track
                                         << ") out of range " << num_frames << " x " << num_tracks);
    PSFM_CHECK_MSG(std::isfinite(o.x) && std::isfinite(o.y),
                   "non-finite observation (frame " << o.frame << ", track " << o.track << ")");
    ++track_count[o.track + 1];
    ++frame_count[o.frame + 1];
  }
  std::partial_sum(track_count.begin(), track_count.end(), track_count.begin());
  std::partial_sum(frame_count.begin(), frame_count.end(), frame_count.begin());
  std::vector<Observation> by_track(obs_.size());
  {
    std::vector<std::int32_t> next(track_count.begin(), track_count.end() - 1);
    for (const Observation& o : obs_) by_track[next[o.track]++] = o;
  }
  {
    std::vector<std::int32_t> next(frame_count.begin(), frame_count.end() - 1);
    for (const Observation& o : by_track) obs_[next[o.frame]++] = o;
  }
  frame_begin_ = std::move(frame_count);
  for (int f = 0; f < num_frames; ++f) {
    for (std::int32_t k = frame_begin_[f] + 1; k < frame_begin_[f + 1]; ++k) {
      PSFM_CHECK_MSG(obs_[k].track != obs_[k - 1].track,
                     "duplicate observation (frame " << f << ", track " << obs_[k].track << ")");
    }
  }
  // Track lists: scanning obs_ in (frame, track) order leaves each list sorted by frame.
  track_begin_ = std::move(track_count);
  track_obs_.resize(obs_.size());
  std::vector<std::int32_t> next(track_begin_.begin(), track_begin_.end() - 1);
  for (std::size_t k = 0; k < obs_.size(); ++k) {
    track_obs_[next[obs_[k].track]++] = static_cast<std::int32_t>(k);
  }
  frames_.resize(num_frames);
  for (int f = 0; f < num_frames; ++f) frames_[f].label = f;
  track_labels_.resize(num_tracks);
  std::iota(track_labels_.begin(), track_labels_.end(), std::int64_t{0});
}

Tracks Tracks::FromMeasurementMatrix(const MatX& W) {
  PSFM_CHECK_MSG(W.rows() % 2 == 0, "a measurement matrix has 2F rows, got " << W.rows());
  const int F = static_cast<int>(W.rows() / 2);
  const int N = static_cast<int>(W.cols());
  std::vector<Observation> obs;
  for (int f = 0; f < F; ++f) {
    for (int j = 0; j < N; ++j) {
      const double x = W(2 * f, j), y = W(2 * f + 1, j);
      if (std::isnan(x) && std::isnan(y)) continue;
      obs.push_back({x, y, f, j});
    }
  }
  return Tracks(F, N, std::move(obs));
}

MatX Tracks::ToMeasurementMatrix() const {
  MatX W = MatX::Constant(2 * num_frames(), num_tracks(), std::numeric_limits<double>::quiet_NaN());
  for (const Observation& o : obs_) {
    W(2 * o.frame, o.track) = o.x;
    W(2 * o.frame + 1, o.track) = o.y;
  }
  return W;
}

const Observation* Tracks::Find(FrameIndex f, TrackIndex t) const {
  const Span<Observation> in_frame = frame_observations(f);
  const Observation* it = std::lower_bound(
      in_frame.begin(), in_frame.end(), t,
      [](const Observation& o, TrackIndex track) { return o.track < track; });
  return (it != in_frame.end() && it->track == t) ? it : nullptr;
}

double Tracks::missing_fraction() const {
  const double cells = static_cast<double>(num_frames()) * num_tracks();
  return cells > 0 ? 1.0 - static_cast<double>(obs_.size()) / cells : 0.0;
}

std::vector<TrackIndex> Tracks::CompleteTracks() const {
  std::vector<TrackIndex> out;
  for (TrackIndex t = 0; t < num_tracks(); ++t) {
    if (track_length(t) == num_frames()) out.push_back(t);
  }
  return out;
}

void Tracks::set_frame_infos(std::vector<FrameInfo> frames) {
  PSFM_CHECK_MSG(static_cast<int>(frames.size()) == num_frames(),
                 frames.size() << " frame infos for " << num_frames() << " frames");
  frames_ = std::move(frames);
}

void Tracks::set_track_labels(std::vector<std::int64_t> labels) {
  PSFM_CHECK_MSG(static_cast<int>(labels.size()) == num_tracks(),
                 labels.size() << " labels for " << num_tracks() << " tracks");
  track_labels_ = std::move(labels);
}

Tracks Tracks::SelectTracks(const std::vector<TrackIndex>& tracks) const {
  std::vector<Observation> obs;
  std::vector<std::int64_t> labels;
  labels.reserve(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const TrackIndex t = tracks[i];
    PSFM_CHECK_MSG(t >= 0 && t < num_tracks(), "track " << t << " out of range");
    for (std::int32_t k : track_observations(t)) {
      Observation o = obs_[k];
      o.track = static_cast<TrackIndex>(i);
      obs.push_back(o);
    }
    labels.push_back(track_labels_[t]);
  }
  Tracks out(num_frames(), static_cast<int>(tracks.size()), std::move(obs));
  out.set_frame_infos(frames_);
  out.set_track_labels(std::move(labels));
  return out;
}

std::vector<int> CameraGroups(const Tracks& tracks, int* num_groups) {
  std::vector<int> group(static_cast<std::size_t>(tracks.num_frames()));
  std::map<std::int64_t, int> of_camera;
  int next = 0;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    const std::int64_t id = tracks.frame_info(f).camera_id;
    if (id < 0) {
      group[f] = next++;
      continue;
    }
    const auto [it, inserted] = of_camera.emplace(id, next);
    if (inserted) ++next;
    group[f] = it->second;
  }
  *num_groups = next;
  return group;
}

void CheckStartFits(const char* stage, const Tracks& tracks, const Cameras& cameras,
                    const Points4& points) {
  PSFM_CHECK_MSG(static_cast<int>(cameras.size()) == tracks.num_frames() &&
                     points.cols() == tracks.num_tracks(),
                 stage << ": the start has " << cameras.size() << " cameras and " << points.cols()
                       << " points for " << tracks.num_frames() << " frames and "
                       << tracks.num_tracks() << " tracks");
}

}  // namespace psfm
