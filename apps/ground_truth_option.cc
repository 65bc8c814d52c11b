#include "ground_truth_option.h"

#include <map>

#include "psfm/eval/ground_truth.h"
#include "psfm/io/points_format.h"
#include "psfm/io/cameras_format.h"
#include "psfm/presentation/report.h"

namespace psfm::cli {

Result<GroundTruthInput> LoadGroundTruth(const std::string& cameras_path,
                                         const std::string& points_path, const Tracks& tracks,
                                         const ValidationSummary& validation) {
  GroundTruthInput truth;
  truth.cameras_path = cameras_path;
  truth.points_path = points_path;
  Result<Cameras> file_cameras = io::ReadCameras(cameras_path);
  if (!file_cameras.ok()) return file_cameras.status();
  if (static_cast<std::int64_t>(file_cameras->size()) != validation.input_frames) {
    return Status::InvalidInput(cameras_path + ": " + std::to_string(file_cameras->size()) +
                                " cameras for an input of " +
                                std::to_string(validation.input_frames) + " frames");
  }
  // A file that names its images (Middlebury's) is matched by name when every
  // frame has one there: tracks made in another order (psfm track --frames)
  // still meet their cameras.
  Result<std::vector<std::string>> names = io::ReadCameraNames(cameras_path);
  if (!names.ok()) return names.status();
  if (!names->empty()) {
    std::map<std::string, std::size_t> by_name;
    for (std::size_t i = 0; i < names->size(); ++i) by_name[(*names)[i]] = i;
    bool all = true;
    for (FrameIndex f = 0; f < tracks.num_frames(); ++f) all = all && by_name.count(tracks.frame_info(f).name) > 0;
    if (all) {
      for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
        truth.cameras.push_back((*file_cameras)[by_name[tracks.frame_info(f).name]]);
      }
      truth.matched_by_name = true;
    }
  }
  for (FrameIndex f = 0; f < tracks.num_frames() && !truth.matched_by_name; ++f) {
    const std::int64_t label = tracks.frame_info(f).label;
    if (label < 0 || label >= static_cast<std::int64_t>(file_cameras->size())) {
      return Status::InvalidInput(cameras_path + ": no camera for frame " + std::to_string(label) +
                                  " (cameras are numbered by frame, from 0)");
    }
    truth.cameras.push_back((*file_cameras)[static_cast<std::size_t>(label)]);
  }
  if (!points_path.empty()) {
    Result<Points3> by_label = io::ReadGroundTruthPoints(points_path);
    if (!by_label.ok()) return by_label.status();
    Result<Points3> points =
        GroundTruthPointsForTracks(*by_label, tracks, validation.input_tracks, points_path);
    if (!points.ok()) return points.status();
    truth.points = std::move(*points);
  }
  return truth;
}

io::Json EvaluateGroundTruth(const GroundTruthInput& truth, const Reconstruction& reconstruction,
                             const Tracks& tracks, std::vector<Warning>* warnings) {
  io::Json json = io::Json::MakeObject();
  json["cameras_file"] = truth.cameras_path;
  if (truth.points) json["points_file"] = truth.points_path;
  const Points3* points = truth.points ? &*truth.points : nullptr;
  Result<GroundTruthEvaluation> e = Status::Failed("not evaluated");
  if (reconstruction.is_metric) {
    std::vector<Vec3> centres;
    for (const MetricCamera& c : reconstruction.metric.cameras) centres.push_back(c.Centre());
    e = EvaluateSimilarity(centres, reconstruction.metric.points, truth.cameras, points, &tracks);
  } else {
    e = EvaluateProjective(reconstruction.cameras, reconstruction.points, truth.cameras, points);
  }
  if (!e.ok()) {
    json["error"] = e.status().message();
    warnings->push_back({"ground_truth_failed", e.status().message()});
    return json;
  }
  json["alignment"] = ToString(e->alignment);
  json["cameras_compared"] = e->cameras_compared;
  json["camera_centre_error_rel"] = e->camera_centre_error_rel;
  json["camera_centre_error_rms"] = e->camera_centre_error_rms;
  if (e->has_points) {
    json["points_compared"] = static_cast<long long>(e->points_compared);
    json["points_missing"] = static_cast<long long>(e->points_missing);
    json["point_error_rel"] = e->point_error_rel;
    json["point_error_mean"] = e->point_error_mean;
    json["point_error_max"] = e->point_error_max;
  }
  json["transform"] = RowMajorJson(e->transform);
  if (e->alignment == GroundTruthAlignment::kSimilarity) {
    json["scale"] = e->scale;
    json["truth_mirrored"] = e->truth_mirrored;
  }
  return json;
}

}  // namespace psfm::cli
