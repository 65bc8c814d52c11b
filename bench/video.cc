// Video-length sequences end to end, as a user meets them: the tracks of a
// ring (synthetic scene (c): the cameras close a 360° loop around the points)
// handed to Reconstruct with the default options, one thread, and timed from
// the tracks to the result. The goal of issue "Video-length sequences": the
// result within 0.2 % of the optimum (the maximum-likelihood cost, from bundle
// adjustment started at the truth, or σ √(1 − (11 F + 3 N − 15) / (2 p)) with
// --no-truth-optimum), in seconds, with peak memory per observation.
//
//   bench_video --frames F [--per-frame W] [--track-length L] [--noise PX]
//               [--threads T] [--init NAME] [--no-truth-optimum] [--seed S] [--trace]
//               [--open] [--segment-frames N] [--segment-iterations N]
//               [--merge-iterations N] [--final-iterations N] [--point-iterations N]
//               [--visibility wedge|lifetime]
//
// --visibility (psfm::RingVisibility): lifetime (the default) puts the points
// anywhere in the ball, each tracked for about L frames, as a video's tracker
// does; wedge (the scene issue "Video-length sequences" was measured on)
// orders the tracks by azimuth, so that a frame sees a wedge of the ball that
// narrows as the ring grows: 1.9 px across at 10 000 frames, a degenerate
// scene (docs/sequences.md). The bench prints the spread.
//
// --open keeps the first half of the frames: an open sequence of the same
// geometry, without the loop (tracks seen once there are dropped).
//
// --per-frame W (default 1000) tracks visible per frame, each seen in about
// --track-length L (default 20) frames: N = F W / L tracks, p = F W
// observations. One size per process, so that the peak resident memory is
// that size's (scene generation included: it is reported apart).
// Prints one CSV header and one row, then each stage's time per observation.
#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

using psfm_bench::PeakResidentMiB;
using psfm_bench::Since;

// The 5–95 % range of a frame's observations along one image axis, the median
// over frames: how far from a line (a plane through the centre) a frame's
// points are.
double FrameSpread(const psfm::Tracks& tracks, int axis) {
  std::vector<double> spreads;
  for (psfm::FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    std::vector<double> values;
    for (const psfm::Observation& o : tracks.frame_observations(f)) {
      values.push_back(axis == 0 ? o.x : o.y);
    }
    if (values.size() < 2) continue;
    std::sort(values.begin(), values.end());
    spreads.push_back(values[values.size() * 19 / 20] - values[values.size() / 20]);
  }
  if (spreads.empty()) return NAN;
  std::nth_element(spreads.begin(), spreads.begin() + spreads.size() / 2, spreads.end());
  return spreads[spreads.size() / 2];
}

int main(int argc, char** argv) {
  int frames = 100, per_frame = 1000, threads = 1;
  double track_length = 20, noise = 0.5;
  std::uint64_t seed = 1;
  bool truth_optimum = true, trace = false, open = false;
  std::string gauge;
  std::string init;
  std::string visibility = "lifetime";
  int segment_frames = -1, segment_iterations = -1, merge_iterations = -1, point_iterations = -1;
  int final_iterations = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&] { return psfm_bench::FlagValue(argc, argv, &i); };
    if (a == "--frames") frames = std::atoi(value());
    else if (a == "--per-frame") per_frame = std::atoi(value());
    else if (a == "--track-length") track_length = std::atof(value());
    else if (a == "--noise") noise = std::atof(value());
    else if (a == "--threads") threads = std::atoi(value());
    else if (a == "--seed") seed = std::strtoull(value(), nullptr, 10);
    else if (a == "--init") init = value();
    else if (a == "--no-truth-optimum") truth_optimum = false;
    else if (a == "--trace") trace = true;
    else if (a == "--open") open = true;
    else if (a == "--visibility") visibility = value();
    else if (a == "--gauge") gauge = value();
    else if (a == "--segment-frames") segment_frames = std::atoi(value());
    else if (a == "--segment-iterations") segment_iterations = std::atoi(value());
    else if (a == "--merge-iterations") merge_iterations = std::atoi(value());
    else if (a == "--final-iterations") final_iterations = std::atoi(value());
    else if (a == "--point-iterations") point_iterations = std::atoi(value());
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  psfm::RingSceneOptions ring;
  ring.num_frames = frames;
  ring.num_tracks = static_cast<int>(std::lround(frames * per_frame / track_length));
  ring.visible_fraction = static_cast<double>(per_frame) / ring.num_tracks;
  ring.noise_px = noise;
  if (visibility == "lifetime") {
    ring.visibility = psfm::RingVisibility::kTrackerLifetime;
  } else if (visibility != "wedge") {
    std::fprintf(stderr, "--visibility is wedge or lifetime, not %s\n", visibility.c_str());
    return 2;
  }
  psfm_bench::RequireValid(ring, "ring scene");
  auto t0 = std::chrono::steady_clock::now();
  psfm::SyntheticScene scene = psfm::MakeRingScene(ring, seed);
  const double generate_s = Since(t0);
  const double scene_mib = PeakResidentMiB();
  if (open) {
    // The first half of the ring only: an open sequence, no loop to close.
    const int kept = frames / 2;
    std::vector<psfm::Observation> obs;
    std::vector<int> seen(static_cast<std::size_t>(scene.tracks.num_tracks()), 0);
    for (const psfm::Observation& o : scene.tracks.observations()) {
      if (o.frame < kept) obs.push_back(o);
    }
    for (const psfm::Observation& o : obs) ++seen[o.track];
    // Only the tracks seen twice, renumbered, so that the formula's 3 N
    // counts the tracks that remain.
    std::vector<int> renumbered(seen.size(), -1);
    int kept_tracks = 0;
    for (std::size_t t = 0; t < seen.size(); ++t) {
      if (seen[t] >= 2) renumbered[t] = kept_tracks++;
    }
    std::vector<psfm::Observation> twice;
    psfm::Points3 kept_points(3, kept_tracks);
    for (std::size_t t = 0; t < seen.size(); ++t) {
      if (renumbered[t] >= 0) kept_points.col(renumbered[t]) = scene.points.col(static_cast<Eigen::Index>(t));
    }
    for (psfm::Observation o : obs) {
      if (renumbered[o.track] < 0) continue;
      o.track = renumbered[o.track];
      twice.push_back(o);
    }
    scene.points = kept_points;
    ring.num_tracks = kept_tracks;
    scene.tracks = psfm::Tracks(kept, kept_tracks, std::move(twice));
    scene.cameras.resize(kept);
    frames = kept;
  }
  const psfm::Tracks& tracks = scene.tracks;
  const double p = static_cast<double>(tracks.num_observations());

  psfm::ReconstructionOptions options;
  options.num_threads = threads;
  if (!init.empty()) options.initialization = init;
  if (!gauge.empty() && !psfm::ParseGauge(gauge, &options.bundle_adjustment.gauge)) {
    std::fprintf(stderr, "unknown gauge %s\n", gauge.c_str());
    return 2;
  }
  if (segment_frames >= 0) options.sequential.segment_frames = segment_frames;
  if (segment_iterations >= 0) options.sequential.segment_iterations = segment_iterations;
  if (merge_iterations >= 0) options.sequential.merge_iterations = merge_iterations;
  if (final_iterations >= 0) options.sequential.final_iterations = final_iterations;
  if (point_iterations >= 0) options.sequential.point_iterations = point_iterations;
  if (trace) {
    options.callback = [](const psfm::IterationRecord& r) {
      std::fprintf(stderr, "  it %d cost %.6g %.5f px at %.3f s\n", r.iteration, r.cost,
                   r.normalized_cost_px, r.time_s);
      return psfm::CallbackReturn::kContinue;
    };
  }
  psfm::Reconstruction result;
  t0 = std::chrono::steady_clock::now();
  const psfm::ReconstructionSummary summary = psfm::Reconstruct(options, tracks, &result);
  const double total_s = Since(t0);
  const double peak_mib = PeakResidentMiB();

  std::printf("route: %s\n", summary.route.c_str());
  std::printf("a frame's points span %.1f px in x and %.1f px in y (5-95 %% range, median frame)\n",
              FrameSpread(tracks, 0), FrameSpread(tracks, 1));
  for (const psfm::StageSummary& s : summary.stages) {
    std::printf("stage %s (%s): %d iterations, %.2f s (%.2f us/obs), %.5f px%s%s\n",
                s.name.c_str(), s.method.c_str(), s.iterations, s.time_s, 1e6 * s.time_s / p,
                s.stats.normalized_cost_px, s.message.empty() ? "" : " - ", s.message.c_str());
  }
  for (const psfm::Warning& w : summary.warnings) {
    std::printf("warning [%s]: %s\n", w.code.c_str(), w.message.c_str());
  }
  std::fflush(stdout);  // before the optimum, which takes a while at 10^6 and more
  const double dof = 11.0 * frames + 3.0 * ring.num_tracks - 15.0;
  double optimum = noise * std::sqrt(std::max(0.0, 1.0 - dof / (2.0 * p)));
  std::string optimum_from = "formula";
  if (truth_optimum) {
    psfm::Cameras cameras = scene.cameras;
    psfm::Points4 points(4, scene.points.cols());
    points.topRows<3>() = scene.points;
    points.row(3).setOnes();
    psfm::BundleAdjustmentOptions b;
    b.record_normalized_cost = false;
    // A loop: the coarse space per segment of a track's length, or CG crawls.
    b.coarse_segment_frames = std::max(8, static_cast<int>(std::lround(track_length)));
    // The ratio needs the optimum to a few 1e-6, not to the default's 1e-10.
    b.function_tolerance = 1e-8;
    const psfm::BundleAdjustmentSummary s = psfm::RunBundleAdjustment(b, tracks, &cameras, &points);
    if (s.IsSolutionUsable() && s.final_normalized_cost_px < optimum * 1.01) {
      optimum = s.final_normalized_cost_px;
      optimum_from = "truth";
    }
  }
  const double cost = summary.success ? summary.final_stats.normalized_cost_px : NAN;
  std::printf("frames,tracks,observations,threads,success,normalized_cost_px,optimum_px,"
              "optimum_from,ratio,total_s,us_per_observation,peak_mib,bytes_per_observation,"
              "scene_mib,generate_s\n");
  std::printf("%d,%d,%.0f,%d,%d,%.5f,%.5f,%s,%.5f,%.2f,%.2f,%.0f,%.0f,%.0f,%.2f\n", frames,
              ring.num_tracks, p, threads, summary.success ? 1 : 0, cost, optimum,
              optimum_from.c_str(), cost / optimum, total_s, 1e6 * total_s / p, peak_mib,
              peak_mib * 1048576.0 / p, scene_mib, generate_s);
  if (!summary.success) std::printf("failed: %s\n", summary.message.c_str());
  return summary.success ? 0 : 1;
}
