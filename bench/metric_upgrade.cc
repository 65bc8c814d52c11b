// The metric upgrade (metric/self_calibration.h) on the Oxford sets with
// ground truth and on the synthetic self-calibration scenes: centre and point
// errors after a similarity alignment, how well the priors hold, time.
//   bench_metric_upgrade [--focal auto|shared|per-frame] [--skew S] [--aspect A] [--pp P]
//                        [--focal-sigma L] [--loss huber,none,...] [--loss-scale PX] [--sets a,b]
// Prints one line per set and loss (the losses from one projective result);
// docs/metric_upgrade.md quotes them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "psfm/core/validation.h"
#include "psfm/eval/ground_truth.h"
#include "psfm/geometry/camera.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/oxford_format.h"
#include "psfm/io/track_io.h"
#include "psfm/metric/self_calibration.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

using namespace psfm;

namespace {

// Errors as eval/ground_truth.h measures them (the similarity fitted to the
// centres for the centres, to the points for the points; a left-handed truth
// by a reflection), and the projective result's, the floor.
void ReportOne(const std::string& name, const Tracks& tracks, const Cameras& truth_cameras,
               const Points3* truth_points, const MetricUpgradeOptions& options,
               const Reconstruction& projective) {
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, tracks, projective.cameras, projective.points, &metric);
  if (!s.success) {
    std::printf("%s: %s\n", name.c_str(), s.BriefReport().c_str());
    return;
  }
  std::vector<Vec3> centres;
  for (const MetricCamera& c : metric.cameras) centres.push_back(c.Centre());
  const Result<GroundTruthEvaluation> e =
      EvaluateSimilarity(centres, metric.points, truth_cameras, truth_points, &tracks);
  if (!e.ok()) {
    std::printf("%s: %s\n", name.c_str(), e.status().ToString().c_str());
    return;
  }
  std::string codes;
  for (const Warning& w : s.warnings) codes += (codes.empty() ? "" : ",") + w.code;
  std::printf(
      "%s: centre %.2f %% point %.2f %%%s | %s f %.1f..%.1f | max skew %.4f aspect-1 %.4f pp %.1f px | "
      "cost %.4f -> %.4f px | critical %.3f planarity %.4f | %d it %.2f s | warnings [%s]\n",
      name.c_str(), 100 * e->camera_centre_error_rel, 100 * e->point_error_rel,
      e->truth_mirrored ? " (left-handed truth)" : "", s.shared_focal_length ? "shared" : "per-frame",
      *std::min_element(s.focal_length_px.begin(), s.focal_length_px.end()),
      *std::max_element(s.focal_length_px.begin(), s.focal_length_px.end()), s.max_skew,
      s.max_aspect_deviation, s.max_principal_point_offset_px, s.initial_normalized_cost_px,
      s.final_normalized_cost_px, s.critical_motion_score, s.centre_planarity, s.iterations,
      s.time_s, codes.c_str());
  if (std::getenv("PSFM_METRIC_VERBOSE")) std::printf("  %s\n  %s\n", s.BriefReport().c_str(), s.focal_length_choice.c_str());
}

void Report(const std::string& name, const Tracks& tracks, const Cameras& truth_cameras,
            const Points3* truth_points, const MetricUpgradeOptions& options,
            const std::vector<RobustLoss>& losses) {
  Reconstruction projective;
  const ReconstructionSummary rs = Reconstruct({}, tracks, &projective);
  if (!rs.IsSolutionUsable()) {
    std::printf("%s: projective reconstruction failed: %s\n", name.c_str(), rs.message.c_str());
    return;
  }
  for (RobustLoss loss : losses) {
    MetricUpgradeOptions o = options;
    o.loss = loss;
    ReportOne(losses.size() > 1 ? name + " [" + ToString(loss) + "]" : name, tracks, truth_cameras,
              truth_points, o, projective);
  }
  const Result<GroundTruthEvaluation> floor =
      EvaluateProjective(projective.cameras, projective.points, truth_cameras, truth_points);
  if (floor.ok()) {
    std::printf("  projective result, projective alignment: centre %.3f %% point %.3f %%\n",
                100 * floor->camera_centre_error_rel, 100 * floor->point_error_rel);
  }
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

int main(int argc, char** argv) {
  MetricUpgradeOptions options;
  bool use_sizes = true;
  std::string sets = "synthetic,synthetic_varying,turntable,house,merton1,dinosaur_trimmed";
  std::vector<RobustLoss> losses = {options.loss};
  std::string data = std::string(PSFM_SOURCE_DIR) + "/../shared/data/";
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string flag = argv[k], value = argv[k + 1];
    if (flag == "--focal") ParseFocalLengthModel(value, &options.focal_length);
    else if (flag == "--skew") options.skew_sigma = std::stod(value);
    else if (flag == "--aspect") options.aspect_sigma = std::stod(value);
    else if (flag == "--pp") options.principal_point_sigma = std::stod(value);
    else if (flag == "--focal-sigma") options.focal_length_log_sigma = std::stod(value);
    else if (flag == "--sets") sets = value;
    else if (flag == "--loss-scale") options.loss_scale_px = std::stod(value);
    else if (flag == "--loss") {
      losses.clear();
      std::stringstream list(value);
      for (std::string name; std::getline(list, name, ',');) {
        RobustLoss loss;
        if (!ParseRobustLoss(name, &loss)) {
          std::fprintf(stderr, "--loss: none, huber or cauchy, not %s\n", name.c_str());
          return 2;
        }
        losses.push_back(loss);
      }
    }
    else if (flag == "--iterations") options.max_iterations = std::stoi(value);
    else if (flag == "--sizes") use_sizes = value != "no";
    else if (flag == "--data") data = value + "/";
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  auto wanted = [&](const std::string& n) { return ("," + sets + ",").find("," + n + ",") != std::string::npos; };
  for (const std::string& n : {std::string("synthetic"), std::string("synthetic_varying"), std::string("turntable")}) {
    if (!wanted(n)) continue;
    SelfCalibrationSceneOptions o;
    if (n == "synthetic_varying") o.focal_variation = 0.2;
    if (n == "turntable") {
      o.motion = SelfCalibrationSceneOptions::Motion::kTurntable;
      o.num_frames = 12;
    }
    const SyntheticScene scene = MakeSelfCalibrationScene(o, n == "synthetic" ? 3 : n == "turntable" ? 7 : 5);
    Report(n, scene.tracks, scene.cameras, &scene.points, options, losses);
  }
  struct Set { const char* name; const char* tracks; const char* cameras; const char* points; int w, h; };
  const Set real[] = {
      {"house", "oxford_house/house.measurements.txt", "oxford_house/house_cameras.txt", "oxford_house/raw/3D/house.p3d", 768, 576},
      {"merton1", "oxford_merton1/merton_1.measurements.txt", "oxford_merton1/merton1_cameras.txt", "oxford_merton1/raw/3D/p3d", 1024, 768},
      {"dinosaur_trimmed", "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", "oxford_dinosaur_trimmed/dino_cameras.txt", nullptr, 720, 576}};
  for (const Set& set : real) {
    if (!wanted(set.name)) continue;
    Result<RawTracks> raw = io::ReadRawTracks(data + set.tracks);
    if (!raw.ok()) {
      std::printf("%s: skipped (%s)\n", set.name, raw.status().ToString().c_str());
      continue;
    }
    Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
    Result<Cameras> cams = io::ReadCameras(data + set.cameras);
    if (!tracks.ok() || !cams.ok()) {
      std::printf("%s: bad data\n", set.name);
      continue;
    }
    Points3 truth;
    if (set.points) {
      Result<Points3> all = io::ParseOxfordPoints(Slurp(data + set.points), set.points);
      if (!all.ok()) continue;
      truth.resize(3, tracks->num_tracks());
      for (int t = 0; t < tracks->num_tracks(); ++t) truth.col(t) = all->col(tracks->track_label(t));
    }
    const Cameras truth_cameras = *cams;
    MetricUpgradeOptions o = options;
    if (use_sizes) o.image_sizes.assign(tracks->num_frames(), {set.w, set.h});
    Report(set.name, *tracks, truth_cameras, set.points ? &truth : nullptr, o, losses);
  }
  return 0;
}
