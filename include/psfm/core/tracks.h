// The observations of point tracks across frames, in the one shape every solver
// needs: contiguous, sorted by frame then track, with visibility indexed both
// ways (the observations of a frame are a slice; those of a track, a list of
// indices). Memory is linear in the number of observations: 24 bytes each plus
// 4 for the track index, plus O(frames + tracks).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "psfm/core/lens.h"
#include "psfm/core/span.h"
#include "psfm/core/types.h"

namespace psfm {

struct Observation {
  double x = 0.0;  // pixels, x = column
  double y = 0.0;  // pixels, y = row, origin top-left
  FrameIndex frame = 0;
  TrackIndex track = 0;
};

struct FrameInfo {
  std::int64_t label = -1;  // the frame's id in the input (index, image id, …)
  std::string name;         // image name where the input has one
  int width = 0;            // image size in pixels, 0 = unknown
  int height = 0;
  // The lens the input describes (BAL's k1, k2 of each camera), in pixels of
  // the tracks, whose observations are then as the lens saw them (distorted);
  // none: the input says nothing about its lens.
  std::optional<RadialDistortion> lens;
  // The input's camera (COLMAP's camera_id): frames with one id were taken
  // with the same intrinsics; -1 = unknown, the frame's own.
  std::int64_t camera_id = -1;
  // The focal length, in pixels, that the input knows (COLMAP's
  // prior_focal_length: from EXIF, not guessed); 0 = unknown.
  double focal_prior = 0.0;
};

class Tracks {
 public:
  Tracks() = default;

  // Trusted construction for code that made its own observations (generators,
  // subsets, tests): indices in range, coordinates finite, at most one
  // observation per (frame, track); breaking that throws UsageError. Input
  // from users goes through ValidateTracks (core/validation.h) instead.
  Tracks(int num_frames, int num_tracks, std::vector<Observation> observations);

  // 2F x N: rows 2f, 2f+1 hold x, y of frame f; NaN (in both) = missing.
  static Tracks FromMeasurementMatrix(const MatX& W);
  MatX ToMeasurementMatrix() const;

  int num_frames() const { return static_cast<int>(frame_begin_.size()) - 1; }
  int num_tracks() const { return static_cast<int>(track_begin_.size()) - 1; }
  std::int64_t num_observations() const { return static_cast<std::int64_t>(obs_.size()); }
  bool empty() const { return obs_.empty(); }

  // All observations, sorted by (frame, track).
  Span<Observation> observations() const { return {obs_.data(), obs_.size()}; }
  const Observation& observation(std::int64_t k) const { return obs_[k]; }

  // The observations of frame f, sorted by track.
  Span<Observation> frame_observations(FrameIndex f) const {
    return {obs_.data() + frame_begin_[f],
            static_cast<std::size_t>(frame_begin_[f + 1] - frame_begin_[f])};
  }
  // Indices into observations() of track t, sorted by frame.
  Span<std::int32_t> track_observations(TrackIndex t) const {
    return {track_obs_.data() + track_begin_[t],
            static_cast<std::size_t>(track_begin_[t + 1] - track_begin_[t])};
  }
  int frame_size(FrameIndex f) const { return frame_begin_[f + 1] - frame_begin_[f]; }
  int track_length(TrackIndex t) const { return track_begin_[t + 1] - track_begin_[t]; }

  // The observation of track t in frame f, or nullptr. O(log frame_size).
  const Observation* Find(FrameIndex f, TrackIndex t) const;

  // 1 - observations / (frames * tracks).
  double missing_fraction() const;
  bool complete() const { return missing_fraction() == 0.0 && !empty(); }
  // Tracks seen in every frame.
  std::vector<TrackIndex> CompleteTracks() const;

  // Metadata carried from the input; defaults when the input had none.
  const FrameInfo& frame_info(FrameIndex f) const { return frames_[f]; }
  const std::vector<FrameInfo>& frame_infos() const { return frames_; }
  void set_frame_infos(std::vector<FrameInfo> frames);
  // The track's id in the input (column, line, point id, …).
  std::int64_t track_label(TrackIndex t) const { return track_labels_[t]; }
  const std::vector<std::int64_t>& track_labels() const { return track_labels_; }
  void set_track_labels(std::vector<std::int64_t> labels);

  // A copy restricted to the given tracks, renumbered in the given order;
  // labels and frame infos follow.
  Tracks SelectTracks(const std::vector<TrackIndex>& tracks) const;

 private:
  std::vector<Observation> obs_;
  std::vector<std::int32_t> frame_begin_{0};  // F + 1 offsets into obs_
  std::vector<std::int32_t> track_begin_{0};  // N + 1 offsets into track_obs_
  std::vector<std::int32_t> track_obs_;       // observation indices grouped by track
  std::vector<FrameInfo> frames_;
  std::vector<std::int64_t> track_labels_;
};

// Frames of one input camera (FrameInfo::camera_id) in one group, numbered
// from 0 in frame order; a frame without a camera id (-1) is a group of its
// own. *num_groups: how many groups.
std::vector<int> CameraGroups(const Tracks& tracks, int* num_groups);

// A refinement's start on entry: one camera per frame and one point per
// track of `tracks`, else a usage error (tier one) naming the stage.
void CheckStartFits(const char* stage, const Tracks& tracks, const Cameras& cameras,
                    const Points4& points);

}  // namespace psfm
