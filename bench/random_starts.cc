// From random starts (`psfm reconstruct --init random --seed S`: random
// cameras, then pOSE by variable projection with its continuation, then
// bundle adjustment), how often the default route reaches the best known
// optimum, and how long it takes, on the shared sets that have one. The
// robustness issue asks for at least 18 of 20 on the trimmed dinosaur (Hong
// et al. report 88–100 % with their best methods on the real sets).
//
//   bench_random_starts [--seeds 20] [DATA_DIR]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/core/validation.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"

int main(int argc, char** argv) {
  psfm_bench::QuietCeresLogging(argv[0]);
  int seeds = 20;
  std::string dir = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else {
      dir = a;
    }
  }
  struct Set {
    const char* path;
    double optimum;
  };
  const std::vector<Set> sets = {{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.114493},
                                 {"oxford_house/house.measurements.txt", 0.441660},
                                 {"oxford_corridor/corridor.measurements.txt", 0.272462}};
  std::printf("set,seed,final_px,reached,pose_iterations,ba_iterations,time_s\n");
  for (const Set& set : sets) {
    psfm::Result<psfm::RawTracks> raw = psfm::io::ReadRawTracks(dir + "/" + set.path);
    if (!raw.ok()) continue;
    psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
    if (!tracks.ok()) continue;
    int reached = 0;
    std::vector<double> times;
    for (int seed = 1; seed <= seeds; ++seed) {
      psfm::ReconstructionOptions options;
      options.initialization = "random";
      options.seed = static_cast<std::uint64_t>(seed);
      psfm::Reconstruction result;
      const psfm::ReconstructionSummary s = psfm::Reconstruct(options, *tracks, &result);
      const double cost = s.IsSolutionUsable() ? s.final_stats.normalized_cost_px : NAN;
      const bool ok = cost <= set.optimum * 1.001;
      reached += ok;
      times.push_back(s.total_time_s);
      const int pose_iterations = s.stages.size() > 1 ? s.stages[1].iterations : -1;
      const int ba_iterations = s.stages.size() > 2 ? s.stages[2].iterations : -1;
      std::printf("%s,%d,%.6f,%d,%d,%d,%.2f\n", set.path, seed, cost, ok, pose_iterations,
                  ba_iterations, s.total_time_s);
      std::fflush(stdout);
    }
    std::sort(times.begin(), times.end());
    std::printf("# %s: %d/%d reached %.6f; median time %.2f s\n", set.path, reached, seeds,
                set.optimum, times[times.size() / 2]);
    std::fflush(stdout);
  }
  return 0;
}
