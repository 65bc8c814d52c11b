#include "psfm/core/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace psfm {
namespace {

std::string FrameName(const RawTracks& raw, std::int32_t f) {
  std::ostringstream out;
  out << "frame " << raw.frames[f].label;
  if (!raw.frames[f].name.empty()) out << " (" << raw.frames[f].name << ")";
  return out.str();
}

// Collects notes up to a cap, counting the rest.
class NoteList {
 public:
  NoteList(std::vector<std::string>* notes, int cap) : notes_(notes), cap_(cap) {}
  void Add(const std::string& kind, std::string note) {
    if (listed_[kind]++ < cap_) {
      notes_->push_back(std::move(note));
    } else {
      ++unlisted_[kind];
    }
  }
  void Finish() {
    for (const auto& [kind, count] : unlisted_) {
      notes_->push_back("... and " + std::to_string(count) + " more " + kind);
    }
  }

 private:
  std::vector<std::string>* notes_;
  int cap_;
  std::unordered_map<std::string, int> listed_;
  std::unordered_map<std::string, std::int64_t> unlisted_;
};

}  // namespace

bool ValidationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "");
  if (min_track_length < 1) return fail("ValidationOptions::min_track_length must be >= 1");
  if (min_points_per_frame < 0) return fail("ValidationOptions::min_points_per_frame must be >= 0");
  if (max_listed < 0) return fail("ValidationOptions::max_listed must be >= 0");
  return true;
}

std::string ValidationSummary::BriefReport() const {
  std::ostringstream out;
  out << input_observations << " observations of " << input_tracks << " tracks in "
      << input_frames << " frames read; dropped " << dropped_observations << " observations ("
      << nonfinite_observations << " non-finite, " << duplicate_observations << " duplicate), "
      << dropped_tracks << " tracks shorter than the minimum, " << dropped_frames << " frames";
  if (!weak_frames.empty()) out << "; " << weak_frames.size() << " frames with too few points";
  return out.str();
}

Result<Tracks> ValidateTracks(const RawTracks& raw, const ValidationOptions& options,
                              ValidationSummary* summary_out) {
  CheckOptions(__func__, options);
  ValidationSummary local;
  ValidationSummary& summary = summary_out ? *summary_out : local;
  summary = ValidationSummary();
  NoteList notes(&summary.notes, options.max_listed);

  const std::int64_t num_raw = static_cast<std::int64_t>(raw.observations.size());
  const std::int32_t num_raw_frames = static_cast<std::int32_t>(raw.frames.size());
  summary.input_frames = num_raw_frames;
  summary.input_observations = num_raw;
  summary.reader_counts = raw.reader_counts;
  if (num_raw >= std::numeric_limits<std::int32_t>::max()) {
    return Status::InvalidInput(LocatedMessage(raw.source, 0, "more than 2^31 observations"));
  }

  std::vector<char> keep(num_raw, 1);
  for (std::int64_t k = 0; k < num_raw; ++k) {
    const RawObservation& o = raw.observations[k];
    if (o.frame < 0 || o.frame >= num_raw_frames) {
      return Status::InvalidInput(LocatedMessage(
          raw.source, o.line,
          "observation of track " + std::to_string(o.track) + " in frame index " +
              std::to_string(o.frame) + ", outside the " + std::to_string(num_raw_frames) +
              " frames of the input"));
    }
    if (!std::isfinite(o.x) || !std::isfinite(o.y)) {
      std::ostringstream m;
      m << "non-finite coordinate (" << o.x << ", " << o.y << ") of track " << o.track << " in "
        << FrameName(raw, o.frame);
      if (options.nonfinite == ValidationOptions::Policy::kReject) {
        return Status::InvalidInput(LocatedMessage(raw.source, o.line, m.str()));
      }
      notes.Add("non-finite observations", LocatedMessage(raw.source, o.line, m.str() + ": dropped"));
      keep[k] = 0;
      ++summary.nonfinite_observations;
    }
  }

  // Order by (track label, frame, input order): duplicates become neighbours,
  // and dense track indices follow the labels' order.
  std::vector<std::int32_t> order(num_raw);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    const RawObservation& oa = raw.observations[a];
    const RawObservation& ob = raw.observations[b];
    return oa.track != ob.track ? oa.track < ob.track : oa.frame < ob.frame;
  });
  {
    std::int64_t distinct = 0;
    for (std::int64_t i = 0; i < num_raw; ++i) {
      if (i == 0 || raw.observations[order[i]].track != raw.observations[order[i - 1]].track) {
        ++distinct;
      }
    }
    summary.input_tracks = distinct;
  }
  for (std::int64_t i = 1; i < num_raw; ++i) {
    const RawObservation& a = raw.observations[order[i - 1]];
    const RawObservation& b = raw.observations[order[i]];
    if (a.track != b.track || a.frame != b.frame) continue;
    std::ostringstream m;
    m << "duplicate observation of track " << b.track << " in " << FrameName(raw, b.frame);
    if (a.line > 0) m << " (also at line " << a.line << ")";
    if (options.duplicates == ValidationOptions::Policy::kReject) {
      return Status::InvalidInput(LocatedMessage(raw.source, b.line, m.str()));
    }
    notes.Add("duplicate observations",
              LocatedMessage(raw.source, b.line, m.str() + ": both dropped"));
    for (std::int64_t j : {i - 1, i}) {
      if (keep[order[j]]) {
        keep[order[j]] = 0;
        ++summary.duplicate_observations;
      }
    }
  }

  // Short tracks and weak frames, to a fixed point: dropping a frame can
  // shorten tracks below the minimum, and dropping those can weaken frames.
  std::vector<char> frame_kept(num_raw_frames, 1);
  std::vector<std::int32_t> frame_points(num_raw_frames);
  std::vector<std::int64_t> short_track_labels;
  for (;;) {
    bool changed = false;
    for (std::int64_t begin = 0; begin < num_raw;) {
      std::int64_t end = begin;
      const std::int64_t label = raw.observations[order[begin]].track;
      int length = 0;
      while (end < num_raw && raw.observations[order[end]].track == label) {
        length += keep[order[end]];
        ++end;
      }
      if (length > 0 && length < options.min_track_length) {
        for (std::int64_t i = begin; i < end; ++i) keep[order[i]] = 0;
        short_track_labels.push_back(label);
        changed = true;
      }
      begin = end;
    }
    std::fill(frame_points.begin(), frame_points.end(), 0);
    for (std::int64_t k = 0; k < num_raw; ++k) frame_points[raw.observations[k].frame] += keep[k];
    bool dropped_frame = false;
    if (options.drop_weak_frames) {
      for (std::int32_t f = 0; f < num_raw_frames; ++f) {
        if (frame_kept[f] && frame_points[f] < options.min_points_per_frame) {
          frame_kept[f] = 0;
          dropped_frame = true;
          ++summary.dropped_frames;
          summary.dropped_frame_labels.push_back(raw.frames[f].label);
          summary.dropped_frame_names.push_back(raw.frames[f].name);
          notes.Add("dropped frames",
                    LocatedMessage(raw.source, 0,
                                   FrameName(raw, f) + " sees " + std::to_string(frame_points[f]) +
                                       " tracks, fewer than " +
                                       std::to_string(options.min_points_per_frame) + ": dropped"));
        }
      }
      if (dropped_frame) {
        for (std::int64_t k = 0; k < num_raw; ++k) {
          if (!frame_kept[raw.observations[k].frame]) keep[k] = 0;
        }
      }
    }
    if (!changed && !dropped_frame) break;
  }
  std::sort(short_track_labels.begin(), short_track_labels.end());
  short_track_labels.erase(std::unique(short_track_labels.begin(), short_track_labels.end()),
                           short_track_labels.end());
  summary.dropped_tracks = static_cast<std::int64_t>(short_track_labels.size());
  for (std::int64_t label : short_track_labels) {
    notes.Add("short tracks", LocatedMessage(raw.source, 0,
                                             "track " + std::to_string(label) + " seen in fewer than " +
                                                 std::to_string(options.min_track_length) +
                                                 " frames: dropped"));
  }

  // Dense numbering of what is left.
  std::vector<std::int32_t> frame_index(num_raw_frames, -1);
  std::vector<FrameInfo> frames;
  for (std::int32_t f = 0; f < num_raw_frames; ++f) {
    if (!frame_kept[f]) continue;
    frame_index[f] = static_cast<std::int32_t>(frames.size());
    frames.push_back(raw.frames[f]);
  }
  std::vector<Observation> obs;
  std::vector<std::int64_t> labels;
  for (std::int64_t i = 0; i < num_raw; ++i) {
    const std::int32_t k = order[i];
    if (!keep[k]) continue;
    const RawObservation& o = raw.observations[k];
    if (labels.empty() || labels.back() != o.track) labels.push_back(o.track);
    obs.push_back({o.x, o.y, frame_index[o.frame], static_cast<TrackIndex>(labels.size() - 1)});
  }
  summary.dropped_observations = num_raw - static_cast<std::int64_t>(obs.size());
  if (obs.empty()) {
    notes.Finish();
    return Status::InvalidInput(LocatedMessage(
        raw.source, 0,
        "no usable observations: " + std::to_string(num_raw) + " read, all dropped (" +
            summary.BriefReport() + ")"));
  }
  const int num_tracks = static_cast<int>(labels.size());
  Tracks tracks(static_cast<int>(frames.size()), num_tracks, std::move(obs));
  tracks.set_frame_infos(std::move(frames));
  tracks.set_track_labels(std::move(labels));

  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    if (tracks.frame_size(f) < options.min_points_per_frame) {
      summary.weak_frames.push_back(f);
      notes.Add("weak frames",
                LocatedMessage(raw.source, 0,
                               "frame " + std::to_string(tracks.frame_info(f).label) + " sees " +
                                   std::to_string(tracks.frame_size(f)) + " tracks, fewer than " +
                                   std::to_string(options.min_points_per_frame) +
                                   " (too few to resect its camera)"));
    }
  }
  notes.Finish();
  return tracks;
}

Points3 GroundTruthPointsFor(const Tracks& tracks, const GroundTruth& truth) {
  Points3 out = Points3::Constant(3, tracks.num_tracks(), std::numeric_limits<double>::quiet_NaN());
  if (!truth.has_points()) return out;
  std::unordered_map<std::int64_t, int> column;
  for (std::size_t i = 0; i < truth.point_labels.size(); ++i) {
    column.emplace(truth.point_labels[i], static_cast<int>(i));
  }
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    auto it = column.find(tracks.track_label(t));
    if (it != column.end()) out.col(t) = truth.points.col(it->second);
  }
  return out;
}

Cameras GroundTruthCamerasFor(const Tracks& tracks, const RawTracks& raw) {
  Cameras out;
  if (!raw.ground_truth.has_cameras()) return out;
  PSFM_CHECK_MSG(raw.ground_truth.cameras.size() == raw.frames.size(),
                 "ground truth has " << raw.ground_truth.cameras.size() << " cameras for "
                                     << raw.frames.size() << " frames");
  std::unordered_map<std::int64_t, std::size_t> by_label;
  for (std::size_t f = 0; f < raw.frames.size(); ++f) by_label.emplace(raw.frames[f].label, f);
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    out.push_back(raw.ground_truth.cameras[by_label.at(tracks.frame_info(f).label)]);
  }
  return out;
}

}  // namespace psfm
