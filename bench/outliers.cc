// Gross outliers on synthetic scene (c), the ring with missing data: wrong
// matches (observations moved --outlier-px in a random direction) at several
// fractions, plus (by default) 5 % of tracks that jump to another point for the last third
// of their frames. For each fraction and seed, three runs of psfm's default
// route: least squares, the Cauchy loss alone, and --remove-outliers. Prints,
// as CSV, the mean error of the true inliers that were kept (pixels), its
// ratio to the clean run's, how many outliers were found and missed, how many
// inliers were removed, and the time; then the mean ratio per fraction and run.
//
//   bench_outliers [--seeds N] [--frames F] [--tracks N] [--outlier-px PX]
//                  [--jump-fraction F]      (default 0.05: every 20th track)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "psfm/eval/reprojection.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

namespace {

using Cell = std::pair<psfm::FrameIndex, psfm::TrackIndex>;

struct Outcome {
  double inlier_mean_px = 0;
  long found = 0, missed = 0, inliers_removed = 0;
  double time_s = 0;
};

Outcome Run(const psfm::SyntheticScene& scene, const std::string& variant) {
  psfm::ReconstructionOptions options;
  if (variant == "cauchy") options.bundle_adjustment.loss = psfm::RobustLoss::kCauchy;
  options.outliers.remove = variant == "remove";
  psfm::Reconstruction result;
  const auto begin = std::chrono::steady_clock::now();
  const psfm::ReconstructionSummary summary = psfm::Reconstruct(options, scene.tracks, &result);
  Outcome out;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (!summary.success) {
    out.inlier_mean_px = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  const std::set<Cell> outliers(scene.outliers.begin(), scene.outliers.end());
  std::set<Cell> removed;
  for (std::int64_t k : result.removed_observations) {
    const psfm::Observation& o = scene.tracks.observation(k);
    removed.insert({o.frame, o.track});
  }
  double sum = 0;
  long count = 0;
  for (const psfm::Observation& o : scene.tracks.observations()) {
    const bool is_outlier = outliers.count({o.frame, o.track}) > 0;
    const bool was_removed = removed.count({o.frame, o.track}) > 0;
    out.found += is_outlier && was_removed;
    out.missed += is_outlier && !was_removed;
    out.inliers_removed += !is_outlier && was_removed;
    if (is_outlier || was_removed) continue;
    sum += psfm::ReprojectionResidual(o, result.cameras[o.frame], result.points.col(o.track)).norm();
    ++count;
  }
  out.inlier_mean_px = sum / static_cast<double>(count);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 3, frames = 30, tracks = 400;
  double outlier_px = 40, jump_fraction = 0.05;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--seeds")) seeds = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--tracks")) tracks = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--outlier-px")) outlier_px = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--jump-fraction")) jump_fraction = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  std::printf("fraction,seed,variant,inlier_mean_px,ratio_to_clean,outliers,found,missed,"
              "inliers_removed,time_s\n");
  std::map<std::pair<double, std::string>, double> ratio_sum;
  for (int seed = 1; seed <= seeds; ++seed) {
    psfm::RingSceneOptions o;
    o.num_frames = frames;
    o.num_tracks = tracks;
    o.visible_fraction = 0.3;
    o.noise_px = 0.5;
    o.outlier_px = outlier_px;
    const double clean = Run(psfm::MakeRingScene(o, seed), "plain").inlier_mean_px;
    for (double fraction : {0.05, 0.10, 0.20}) {
      o.outlier_fraction = fraction;
      o.jump_fraction = jump_fraction;
      const psfm::SyntheticScene scene = psfm::MakeRingScene(o, seed);
      for (const char* variant : {"plain", "cauchy", "remove"}) {
        const Outcome r = Run(scene, variant);
        const double ratio = r.inlier_mean_px / clean;
        ratio_sum[{fraction, variant}] += ratio;
        std::printf("%.2f,%d,%s,%.4f,%.4f,%zu,%ld,%ld,%ld,%.3f\n", fraction, seed, variant,
                    r.inlier_mean_px, ratio, scene.outliers.size(), r.found, r.missed,
                    r.inliers_removed, r.time_s);
      }
    }
  }
  std::printf("\nmean ratio of the kept inliers' error to the clean run's, over %d seeds\n", seeds);
  for (const auto& [key, sum] : ratio_sum) {
    std::printf("%.2f %-6s %.4f\n", key.first, key.second.c_str(), sum / seeds);
  }
  return 0;
}
