#include "psfm/presentation/outputs.h"

#include <filesystem>

#include "psfm/core/check.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/lens_format.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"
#include "psfm/presentation/pictures.h"
#include "psfm/presentation/report.h"
#include "psfm/screening/outliers.h"

namespace psfm {
namespace {

std::string InFolder(const std::string& dir, const char* name) {
  return (std::filesystem::path(dir) / name).string();
}

// The model is written from the tracks the result was fitted to, so that its
// 2D points and their errors are those of the fit.
Status WriteColmap(const std::string& dir, const Tracks& fitted, const Reconstruction& reconstruction,
                   OutputsWritten* written) {
  if (!reconstruction.is_metric) {
    written->warnings.push_back({"colmap_not_written",
                                 "the metric upgrade did not succeed, so no COLMAP model was "
                                 "written to " + dir});
    return Status::Ok();
  }
  std::vector<Mat3> K, R;
  std::vector<Vec3> t;
  SplitMetricCameras(reconstruction.metric.cameras, &K, &R, &t);
  io::ColmapWriteSummary& colmap = written->colmap;
  if (Status s = io::WriteColmapModel(dir, fitted, K, R, t, reconstruction.metric.points, &colmap,
                                      reconstruction.lenses.empty() ? nullptr : &reconstruction.lenses);
      !s.ok()) {
    return s;
  }
  written->colmap_dir = dir;
  if (colmap.max_lens_mismatch_px > 0.1) {
    written->warnings.push_back(
        {"colmap_lens_approximated",
         "COLMAP's RADIAL model has one focal length and its distortion about the principal "
         "point: the cameras written to " + dir + " place the observations up to " +
             std::to_string(colmap.max_lens_mismatch_px) +
             " px from where psfm's lenses (about the image centre) put them"});
  }
  if (colmap.max_relative_skew > 0) {
    written->warnings.push_back(
        {"colmap_skew_dropped", "COLMAP's camera models have no skew: a relative skew of up to " +
                                    std::to_string(colmap.max_relative_skew) + " was left out of " +
                                    dir});
  }
  return Status::Ok();
}

Status WriteCamerasFile(const std::string& path, const Reconstruction& reconstruction) {
  // The header says which frame the matrices are in and where their factors are.
  const char* what =
      reconstruction.is_metric
          ? "psfm metric cameras K [R | t], one 3x4 matrix per frame, pixels (K, R, t in "
            "report.json's metric.frames)"
      : reconstruction.is_turntable
          ? "psfm turntable cameras A G(angle), one 3x4 matrix per frame, pixels (A and the "
            "angles in report.json's turntable)"
          : "psfm projective cameras, one 3x4 matrix per frame, pixels";
  return io::WriteCameras(path, reconstruction.cameras, what);
}

Status WriteLensesFile(const std::string& path, const std::string& source, const Tracks& tracks,
                       const ReconstructionSummary& summary, const Reconstruction& reconstruction) {
  std::vector<io::LensEntry> lenses;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    lenses.push_back({tracks.frame_info(f).label, reconstruction.lenses[f]});
  }
  const std::string how = summary.distortion.model == DistortionModel::kNone
                              ? "the input's lenses, not fitted (--distortion none)"
                              : std::string("fitted by bundle adjustment (--distortion ") +
                                    ToString(summary.distortion.model) + ")";
  return io::WriteLenses(path, lenses,
                         "psfm lenses of " + source + ": " + how +
                             "; cameras.txt projects to undistorted pixels, these lenses "
                             "distort them into the input's");
}

// By the labels of the input, so that a script can look the observations up
// in its own track file.
Status WriteRemovedObservations(const std::string& path, const Tracks& tracks,
                                const std::vector<std::int64_t>& removed) {
  std::string text =
      "# observations psfm reconstruct --remove-outliers removed (report.json's outliers)\n"
      "# FRAME_LABEL TRACK_LABEL X Y\n";
  for (std::int64_t k : removed) {
    const Observation& o = tracks.observation(k);
    text += std::to_string(tracks.frame_info(o.frame).label) + " " +
            std::to_string(tracks.track_label(o.track)) + " " + io::FormatDouble(o.x) + " " +
            io::FormatDouble(o.y) + "\n";
  }
  return io::WriteStringToFile(path, text);
}

Status WritePointsFile(const std::string& path, const Tracks& tracks,
                       const Reconstruction& reconstruction, io::PlyWriteSummary* ply) {
  io::PlyExtras extras;
  if (reconstruction.is_metric) {
    extras.comments.push_back(
        "metric reconstruction (self-calibrated): points and camera centres in a Euclidean "
        "frame, up to a similarity");
    for (const MetricCamera& c : reconstruction.metric.cameras) {
      extras.camera_centres.push_back(c.Centre());
    }
  } else {
    extras.comments.push_back(
        "projective reconstruction: the points are defined up to a 3D projective transformation "
        "(psfm reconstruct --metric gives a metric one)");
  }
  return io::WritePly(path, reconstruction.points, tracks.track_labels(), ply, extras);
}

}  // namespace

bool OutputOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "OutputOptions: ");
  if (input_source.empty()) return fail("input_source is empty (report.json names its input)");
  if (ground_truth && !ground_truth->is_object()) {
    return fail("ground_truth must be a JSON object (report.json's ground_truth)");
  }
  return true;
}

std::string OutputsWritten::BriefReport() const {
  std::string text = report + ", " + cameras + ", " + points + " (" + std::to_string(ply.written) +
                     " points";
  if (ply.skipped) text += ", " + std::to_string(ply.skipped) + " at infinity left out";
  text += ")";
  for (const std::string& picture : pictures) text += ", " + picture;
  if (!colmap_dir.empty()) {
    text += ", " + colmap_dir + " (COLMAP model: " + std::to_string(colmap.images) + " images, " +
            std::to_string(colmap.points) + " points)";
  }
  if (!outliers.empty()) text += ", " + outliers;
  if (!distortion.empty()) text += ", " + distortion;
  return text;
}

Tracks FittedTracks(const Tracks& tracks, const Reconstruction& reconstruction) {
  if (reconstruction.removed_observations.empty()) return tracks;
  std::vector<std::int64_t> removed = reconstruction.removed_observations;
  return RemoveObservations(tracks, &removed);
}

Status WriteReconstructionOutputs(const OutputOptions& options, const Tracks& tracks,
                                  ReconstructionSummary* summary,
                                  const Reconstruction& reconstruction, OutputsWritten* written) {
  StartStage(__func__, options, summary, written);
  *written = OutputsWritten();
  const Tracks fitted = FittedTracks(tracks, reconstruction);
  const std::string& dir = options.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::IoError(dir + ": cannot create the output folder: " + ec.message());
  if (!options.colmap_dir.empty() && summary->success) {
    if (Status s = WriteColmap(options.colmap_dir, fitted, reconstruction, written); !s.ok()) {
      return s;
    }
    summary->warnings.insert(summary->warnings.end(), written->warnings.begin(),
                             written->warnings.end());
  }

  const std::string report_path =
      options.report_path.empty() ? InFolder(dir, "report.json") : options.report_path;
  const io::Json input =
      MakeInputReport(tracks, options.validation, options.input_source, options.input_format);
  io::Json report = MakeReport(input, options.validation, *summary, &reconstruction);
  if (options.ground_truth) report["ground_truth"] = *options.ground_truth;
  if (Status s = io::WriteStringToFile(report_path, report.Dump(2) + "\n"); !s.ok()) return s;
  written->report = report_path;
  if (!summary->success) return Status::Ok();

  if (Status s = WriteReconstructionPictures(dir, fitted, *summary, reconstruction,
                                             &written->pictures);
      !s.ok()) {
    return s;
  }
  const std::string cameras_path = InFolder(dir, "cameras.txt");
  if (Status s = WriteCamerasFile(cameras_path, reconstruction); !s.ok()) return s;
  written->cameras = cameras_path;
  if (!reconstruction.lenses.empty()) {
    const std::string path = InFolder(dir, "distortion.txt");
    if (Status s = WriteLensesFile(path, options.input_source, tracks, *summary, reconstruction);
        !s.ok()) {
      return s;
    }
    written->distortion = path;
  }
  if (summary->has_outliers) {
    const std::string path = InFolder(dir, "outliers.txt");
    if (Status s = WriteRemovedObservations(path, tracks, reconstruction.removed_observations);
        !s.ok()) {
      return s;
    }
    written->outliers = path;
  }
  const std::string points_path = InFolder(dir, "points.ply");
  if (Status s = WritePointsFile(points_path, tracks, reconstruction, &written->ply); !s.ok()) {
    return s;
  }
  written->points = points_path;
  return Status::Ok();
}

}  // namespace psfm
