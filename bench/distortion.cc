// Radial distortion end to end (issue "Real lenses"): a ring seen through
// known lenses, handed to Reconstruct as a user's tracks are (image size
// known, no lens information: the lenses start at none), with
// --distortion per-frame, shared and none, against the same scene without
// distortion. Prints one CSV row per run: the cost against the truth's (the
// noise level: the true cameras, points and lenses), the lenses' errors, the
// bundle adjustment's iterations and time per iteration, and with --metric the
// camera centres' error after the metric upgrade.
//
//   bench_distortion [--frames F] [--k1 K1] [--k1-spread S] [--k2 K2] [--noise PX]
//                    [--per-frame W] [--tracks N] [--metric] [--seed S] [--threads T]
//                    [--models LIST]
//
// Frame f's k1 is K1 + S (f / (F − 1) − 1/2) (default S 0: one lens); the
// ring's points fill most of the image (ρ up to about 0.7 of the
// half-diagonal). --models: comma-separated, default "per-frame,shared,none".
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/eval/ground_truth.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

using psfm_bench::Since;

namespace {

struct Run {
  std::string scene, model;
  bool success = false;
  double cost = NAN, truth = NAN, k1_error_max = NAN, k1_error_median = NAN, k2_error_max = NAN;
  int ba_iterations = 0;
  double ba_s = NAN, total_s = NAN, centre_error = NAN;
  std::string message;
};

void Print(const Run& r) {
  std::printf("%s,%s,%d,%.5f,%.5f,%.4f,%.4f,%.4f,%.4f,%d,%.3f,%.4f,%.3f,%.3f%s%s\n", r.scene.c_str(),
              r.model.c_str(), r.success ? 1 : 0, r.cost, r.truth, r.cost / r.truth, r.k1_error_max,
              r.k1_error_median, r.k2_error_max, r.ba_iterations, r.ba_s,
              r.ba_iterations > 0 ? r.ba_s / r.ba_iterations : NAN, 100 * r.centre_error, r.total_s,
              r.message.empty() ? "" : ",", r.message.c_str());
}

// The tracks as a user has them: the image size, no lens.
psfm::Tracks WithoutLensInformation(const psfm::Tracks& tracks) {
  psfm::Tracks out = tracks;
  std::vector<psfm::FrameInfo> infos = tracks.frame_infos();
  for (psfm::FrameInfo& info : infos) info.lens.reset();
  out.set_frame_infos(std::move(infos));
  return out;
}

Run Reconstructs(const std::string& scene_name, const psfm::SyntheticScene& scene,
                 const std::vector<psfm::RadialDistortion>& truth_lenses, const std::string& model,
                 bool metric, int threads) {
  Run r;
  r.scene = scene_name;
  r.model = model;
  r.truth = psfm::ReprojectionStats(scene.tracks, scene.cameras, psfm::HomogeneousPoints(scene.points),
                                    truth_lenses)
                .normalized_cost_px;
  psfm::ReconstructionOptions options;
  options.distortion = model;
  options.metric = metric;
  options.num_threads = threads;
  psfm::Reconstruction result;
  const auto t0 = std::chrono::steady_clock::now();
  const psfm::ReconstructionSummary s =
      psfm::Reconstruct(options, WithoutLensInformation(scene.tracks), &result);
  r.total_s = Since(t0);
  r.success = s.success;
  if (!s.success) {
    r.message = s.message;
    return r;
  }
  r.cost = s.final_stats.normalized_cost_px;
  for (const psfm::StageSummary& stage : s.stages) {
    if (stage.name != "bundle_adjustment") continue;
    r.ba_iterations += stage.iterations;
    r.ba_s = (std::isnan(r.ba_s) ? 0.0 : r.ba_s) + stage.time_s;
  }
  if (!result.lenses.empty()) {
    std::vector<double> k1_errors;
    r.k2_error_max = 0;
    for (std::size_t f = 0; f < truth_lenses.size(); ++f) {
      k1_errors.push_back(std::abs(result.lenses[f].k1 - truth_lenses[f].k1));
      r.k2_error_max = std::max(r.k2_error_max, std::abs(result.lenses[f].k2 - truth_lenses[f].k2));
    }
    std::sort(k1_errors.begin(), k1_errors.end());
    r.k1_error_max = k1_errors.back();
    r.k1_error_median = k1_errors[k1_errors.size() / 2];
  }
  if (metric && result.is_metric) {
    std::vector<psfm::Vec3> centres;
    for (const psfm::MetricCamera& c : result.metric.cameras) centres.push_back(c.Centre());
    const psfm::Result<psfm::GroundTruthEvaluation> e =
        psfm::EvaluateSimilarity(centres, result.metric.points, scene.cameras, &scene.points);
    if (e.ok()) r.centre_error = e->camera_centre_error_rel;
  } else if (metric) {
    r.message = "the metric upgrade did not succeed";
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 30, per_frame = 0, tracks = 600, threads = 1;
  double k1 = -0.2, k1_spread = 0.0, k2 = 0.0, noise = 0.5;
  bool metric = false;
  std::uint64_t seed = 1;
  std::string models = "per-frame,shared,none";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&] { return psfm_bench::FlagValue(argc, argv, &i); };
    if (a == "--frames") frames = std::atoi(value());
    else if (a == "--k1") k1 = std::atof(value());
    else if (a == "--k1-spread") k1_spread = std::atof(value());
    else if (a == "--k2") k2 = std::atof(value());
    else if (a == "--noise") noise = std::atof(value());
    else if (a == "--per-frame") per_frame = std::atoi(value());
    else if (a == "--tracks") tracks = std::atoi(value());
    else if (a == "--metric") metric = true;
    else if (a == "--seed") seed = std::strtoull(value(), nullptr, 10);
    else if (a == "--threads") threads = std::atoi(value());
    else if (a == "--models") models = value();
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  psfm::RingSceneOptions ring;
  ring.num_frames = frames;
  ring.num_tracks = tracks;
  // Each point seen in about a third of the ring, or W a frame with --per-frame.
  ring.visible_fraction = per_frame > 0 ? static_cast<double>(per_frame) / tracks : 0.35;
  ring.ring_radius = 2.2;
  ring.focal_px = 900;
  ring.noise_px = noise;
  ring.visibility = psfm::RingVisibility::kTrackerLifetime;
  psfm_bench::RequireValid(ring, "ring scene");
  const psfm::SyntheticScene pinhole = psfm::MakeRingScene(ring, seed);
  std::vector<psfm::RadialDistortion> lenses, none;
  for (int f = 0; f < frames; ++f) {
    const double t = frames > 1 ? static_cast<double>(f) / (frames - 1) - 0.5 : 0.0;
    lenses.push_back(psfm::ImageLens(ring.image_size, ring.image_size, k1 + k1_spread * t, k2));
    none.push_back(psfm::ImageLens(ring.image_size, ring.image_size, 0.0, 0.0));
  }
  const psfm::SyntheticScene distorted = psfm::WithLenses(pinhole, lenses, seed);
  std::printf("# %d frames, %d tracks, %lld observations, k1 %g (spread %g), k2 %g, noise %g px\n",
              frames, tracks, static_cast<long long>(pinhole.tracks.num_observations()), k1,
              k1_spread, k2, noise);
  std::printf("scene,model,success,cost_px,truth_px,ratio,k1_error_max,k1_error_median,"
              "k2_error_max,ba_iterations,ba_s,ba_s_per_iteration,centre_error_pct,total_s\n");
  // The same scene without distortion, as the pipeline sees it by default.
  Print(Reconstructs("pinhole", psfm::WithLenses(pinhole, none, seed), none, "none", metric, threads));
  std::stringstream list(models);
  std::string model;
  while (std::getline(list, model, ',')) {
    Print(Reconstructs("distorted", distorted, lenses, model, metric, threads));
  }
  return 0;
}
