#include "psfm/presentation/report.h"

#include <cmath>
#include <map>
#include <sstream>

#include "psfm/geometry/radial_distortion.h"

namespace psfm {

io::Json MakeInputReport(const Tracks& tracks, const ValidationSummary& validation,
                         const std::string& source, const std::string& format) {
  io::Json input = io::Json::MakeObject();
  input["frames"] = tracks.num_frames();
  input["tracks"] = tracks.num_tracks();
  input["observations"] = tracks.num_observations();
  input["missing_fraction"] = tracks.missing_fraction();
  input["dropped_tracks"] = validation.dropped_tracks;
  input["dropped_observations"] = validation.dropped_observations;
  // Beyond the required fields: where the data came from and the details.
  input["source"] = source;
  input["format"] = format;
  input["read_frames"] = validation.input_frames;
  input["read_tracks"] = validation.input_tracks;
  input["read_observations"] = validation.input_observations;
  input["nonfinite_observations"] = validation.nonfinite_observations;
  input["duplicate_observations"] = validation.duplicate_observations;
  input["dropped_frames"] = validation.dropped_frames;
  io::Json weak = io::Json::MakeArray();
  for (FrameIndex f : validation.weak_frames) weak.push_back(tracks.frame_info(f).label);
  input["weak_frames"] = std::move(weak);
  // Track-length histogram: length -> number of tracks, ascending.
  std::map<int, long long> lengths;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) ++lengths[tracks.track_length(t)];
  io::Json histogram = io::Json::MakeArray();
  for (const auto& [length, count] : lengths) {
    io::Json bin = io::Json::MakeObject();
    bin["length"] = length;
    bin["tracks"] = count;
    histogram.push_back(std::move(bin));
  }
  input["track_length_histogram"] = std::move(histogram);
  if (!validation.reader_counts.empty()) {
    io::Json reader = io::Json::MakeObject();
    for (const auto& [name, count] : validation.reader_counts) reader[name] = count;
    input["reader"] = std::move(reader);
  }
  io::Json notes = io::Json::MakeArray();
  for (const std::string& n : validation.notes) notes.push_back(n);
  input["validation_notes"] = std::move(notes);
  return input;
}

std::vector<Warning> ValidationWarnings(const ValidationSummary& validation) {
  std::vector<Warning> out;
  if (!validation.weak_frames.empty()) {
    std::ostringstream m;
    m << validation.weak_frames.size() << " frame(s) see too few tracks to resect a camera";
    out.push_back({"weak_frames", m.str()});
  }
  if (!validation.dropped_frame_labels.empty()) {
    std::ostringstream m;
    m << "frame(s)";
    for (std::size_t k = 0; k < validation.dropped_frame_labels.size() && k < 10; ++k) {
      m << (k ? ", " : " ") << validation.dropped_frame_labels[k];
      if (k < validation.dropped_frame_names.size() && !validation.dropped_frame_names[k].empty()) {
        m << " (" << validation.dropped_frame_names[k] << ")";
      }
    }
    if (validation.dropped_frame_labels.size() > 10) {
      m << " and " << validation.dropped_frame_labels.size() - 10 << " more";
    }
    m << " saw too few tracks to resect a camera: dropped, with no camera in the result; the "
         "other frames were reconstructed";
    out.push_back({"dropped_frames", m.str()});
  }
  if (validation.dropped_observations > 0) {
    out.push_back({"dropped_input", validation.BriefReport()});
  }
  return out;
}

io::Json RowMajorJson(const MatX& M) {
  io::Json array = io::Json::MakeArray();
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    for (Eigen::Index c = 0; c < M.cols(); ++c) array.push_back(M(r, c));
  }
  return array;
}

io::Json ErrorStatsJson(const ErrorStats& stats) {
  io::Json j = io::Json::MakeObject();
  j["normalized_cost_px"] = stats.normalized_cost_px;
  j["mean_error_px"] = stats.mean_px;
  j["max_error_px"] = stats.max_px;
  j["rms_error_px"] = stats.rms_px;
  j["observations"] = stats.count;
  j["invalid_observations"] = stats.invalid;
  return j;
}

namespace {

io::Json MetricJson(const MetricUpgradeSummary& m, const Reconstruction* reconstruction) {
  io::Json json = io::Json::MakeObject();
  json["success"] = m.success;
  if (!m.message.empty()) json["message"] = m.message;
  json["shared_focal_length"] = m.shared_focal_length;
  json["focal_lengths"] = m.focal_lengths;
  json["focal_length_choice"] = m.focal_length_choice;
  json["loss"] = ToString(m.loss);
  json["loss_scale_px"] = m.loss_scale_px;
  json["critical_motion_score"] = m.critical_motion_score;
  json["linear_null_ratio"] = m.linear_null_ratio;
  json["max_skew"] = m.max_skew;
  json["max_aspect_deviation"] = m.max_aspect_deviation;
  json["max_principal_point_offset_px"] = m.max_principal_point_offset_px;
  json["initial_normalized_cost_px"] = m.initial_normalized_cost_px;
  json["final_normalized_cost_px"] = m.final_normalized_cost_px;
  json["iterations"] = m.iterations;
  json["time_s"] = m.time_s;
  io::Json frames = io::Json::MakeArray();
  const bool have_cameras = reconstruction != nullptr && reconstruction->is_metric;
  for (std::size_t f = 0; f < m.focal_length_px.size(); ++f) {
    io::Json frame = io::Json::MakeObject();
    frame["focal_length_px"] = m.focal_length_px[f];
    if (f < m.skew.size()) frame["skew"] = m.skew[f];
    if (f < m.aspect_ratio.size()) frame["aspect_ratio"] = m.aspect_ratio[f];
    if (f < m.principal_point_offset_px.size()) {
      frame["principal_point_offset_px"] = m.principal_point_offset_px[f];
    }
    if (have_cameras && f < reconstruction->metric.cameras.size()) {
      const MetricCamera& c = reconstruction->metric.cameras[f];
      frame["K"] = RowMajorJson(c.K);
      frame["R"] = RowMajorJson(c.R);
      frame["t"] = RowMajorJson(c.t);
      frame["centre"] = RowMajorJson(c.Centre());
    }
    frames.push_back(std::move(frame));
  }
  json["frames"] = std::move(frames);
  return json;
}

io::Json TurntableJson(const TurntableSummary& t, const Reconstruction* reconstruction) {
  io::Json json = io::Json::MakeObject();
  json["success"] = t.success;
  json["message"] = t.message;
  json["axis_residual"] = t.fit.axis_residual;
  json["plane_residual"] = t.fit.plane_residual;
  json["ellipse_residual"] = t.fit.ellipse_residual;
  json["input_normalized_cost_px"] = t.input_stats.normalized_cost_px;
  json["initial_normalized_cost_px"] = t.initial_stats.normalized_cost_px;
  json["final_normalized_cost_px"] = t.final_stats.normalized_cost_px;
  json["iterations"] = t.iterations;
  json["time_s"] = t.time_s;
  io::Json angles = io::Json::MakeArray();
  for (double a : t.angles_deg) angles.push_back(a);
  json["angles_deg"] = std::move(angles);
  if (reconstruction != nullptr && reconstruction->is_turntable) {
    json["A"] = RowMajorJson(reconstruction->turntable.A);
    json["reference_frame"] = reconstruction->turntable.reference_frame;
  }
  return json;
}

io::Json OutliersJson(const OutlierSummary& o) {
  io::Json json = io::Json::MakeObject();
  json["rounds"] = o.rounds;
  json["sigma_px"] = o.sigma_px;
  json["threshold_px"] = o.threshold_px;
  json["observations_removed"] = o.observations_removed;
  json["observations_orphaned"] = o.observations_orphaned;
  json["tracks_affected"] = o.tracks_affected;
  json["tracks_removed"] = o.tracks_removed;
  io::Json frames = io::Json::MakeArray();
  for (FrameIndex f : o.frames_kept) frames.push_back(f);
  json["frames_kept"] = std::move(frames);
  io::Json listed = io::Json::MakeArray();
  for (const std::string& item : o.listed) listed.push_back(item);
  json["listed"] = std::move(listed);
  return json;
}

io::Json DistortionJson(const DistortionSummary& d, const Reconstruction* reconstruction) {
  io::Json json = io::Json::MakeObject();
  json["model"] = ToString(d.model);
  json["from_input"] = d.from_input;
  io::Json held = io::Json::MakeArray();
  for (FrameIndex f : d.held) held.push_back(static_cast<std::int64_t>(f));
  json["held"] = std::move(held);
  io::Json frames = io::Json::MakeArray();
  const std::vector<RadialDistortion>& fitted =
      reconstruction != nullptr && !reconstruction->lenses.empty() ? reconstruction->lenses : d.start;
  for (std::size_t f = 0; f < fitted.size(); ++f) {
    const RadialDistortion& lens = fitted[f];
    io::Json frame = io::Json::MakeObject();
    frame["frame"] = static_cast<std::int64_t>(f);
    io::Json centre = io::Json::MakeArray();
    centre.push_back(lens.centre.x());
    centre.push_back(lens.centre.y());
    frame["centre_px"] = std::move(centre);
    frame["unit_px"] = lens.unit;
    frame["k1"] = lens.k1;
    frame["k2"] = lens.k2;
    // Where the radial map stops increasing (units of ρ; null: nowhere).
    const double fold = MonotoneRadius(lens.k1, lens.k2);
    if (std::isfinite(fold)) {
      frame["fold_radius"] = fold;
    } else {
      frame["fold_radius"] = io::Json();
    }
    if (f < d.start.size()) {
      frame["k1_start"] = d.start[f].k1;
      frame["k2_start"] = d.start[f].k2;
    }
    frames.push_back(std::move(frame));
  }
  json["frames"] = std::move(frames);
  return json;
}

}  // namespace

io::Json MakeReport(const io::Json& input, const ValidationSummary& validation,
                    const ReconstructionSummary& summary, const Reconstruction* reconstruction) {
  io::Json report = io::Json::MakeObject();
  report["schema_version"] = kReportSchemaVersion;
  report["input"] = input;
  io::Json stages = io::Json::MakeArray();
  for (const StageSummary& s : summary.stages) {
    io::Json stage = io::Json::MakeObject();
    stage["name"] = s.name;
    stage["method"] = s.method;
    if (!s.start.empty()) stage["start"] = s.start;
    if (!s.solver.empty()) stage["solver"] = s.solver;
    stage["iterations"] = s.iterations;
    stage["termination"] = ToString(s.termination);
    stage["message"] = s.message;
    stage["time_s"] = s.time_s;
    stage["normalized_cost_px"] = s.stats.normalized_cost_px;
    stage["mean_error_px"] = s.stats.mean_px;
    stage["max_error_px"] = s.stats.max_px;
    io::Json history = io::Json::MakeArray();
    for (const IterationRecord& r : s.history) {
      io::Json h = io::Json::MakeObject();
      h["iteration"] = r.iteration;
      h["cost"] = r.cost;
      h["normalized_cost_px"] = r.normalized_cost_px;
      h["mean_error_px"] = r.mean_error_px;
      h["max_error_px"] = r.max_error_px;
      h["time_s"] = r.time_s;
      history.push_back(std::move(h));
    }
    stage["history"] = std::move(history);
    stages.push_back(std::move(stage));
  }
  report["route"] = summary.route;
  report["stages"] = std::move(stages);
  io::Json final_errors = ErrorStatsJson(summary.final_stats);
  if (summary.has_resected_stats) final_errors["resected"] = ErrorStatsJson(summary.resected_stats);
  report["final"] = std::move(final_errors);
  if (summary.has_metric) report["metric"] = MetricJson(summary.metric, reconstruction);
  if (summary.has_outliers) report["outliers"] = OutliersJson(summary.outliers);
  if (summary.has_distortion) {
    report["distortion"] = DistortionJson(summary.distortion, reconstruction);
  }
  if (summary.has_turntable) report["turntable"] = TurntableJson(summary.turntable, reconstruction);
  report["success"] = summary.success;
  if (!summary.success) report["message"] = summary.message;
  io::Json warnings = io::Json::MakeArray();
  std::vector<Warning> all = ValidationWarnings(validation);
  all.insert(all.end(), summary.warnings.begin(), summary.warnings.end());
  for (const Warning& w : all) {
    io::Json j = io::Json::MakeObject();
    j["code"] = w.code;
    j["message"] = w.message;
    warnings.push_back(std::move(j));
  }
  report["warnings"] = std::move(warnings);
  report["total_time_s"] = summary.total_time_s;
  return report;
}

}  // namespace psfm
