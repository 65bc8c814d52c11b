// Bundle adjustment per gauge on the real sets: from psfm's incremental
// initialization (defaults), RunBundleAdjustment with its defaults in each
// gauge, ORTHO on its three charts (affine: the default; smooth; paper:
// Bartoli's rotation charts). Per set and variant: LM iterations, time of the call, final
// normalized cost, the reference frames used, and the time divided by the
// default ORTHO's (medians over --repeats runs, each run timing every variant
// once, so that the machine's load cancels in the ratio).
//
//   bench_ba_gauges [--data ../shared/data] [--repeats 3]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/validation.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/track_io.h"

#include "gauge_variants.h"

namespace {

using psfm_bench::kGaugeVariants;
using psfm_bench::kNumGaugeVariants;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  psfm_bench::QuietCeresLogging(argv[0]);
  std::string data = "../shared/data";
  int repeats = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    if (a == "--repeats" && i + 1 < argc) repeats = std::max(1, std::atoi(argv[++i]));
  }
  const char* sets[] = {"oxford_house/house.measurements.txt",
                        "oxford_corridor/corridor.measurements.txt",
                        "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt",
                        "oxford_library/library.measurements.txt",
                        "oxford_merton1/merton_1.measurements.txt",
                        "blender_tracks/desktop_tracks.txt",
                        "blender_tracks/backyard_tracks.txt",
                        "hopkins155/1R2RC_g1.measurements.txt"};
  std::printf("set,variant,iterations,time_s,final_px,reference_frames,time_ratio_to_ortho\n");
  for (const char* relative : sets) {
    const std::string path = data + "/" + relative;
    const psfm::Result<psfm::RawTracks> raw = psfm::io::ReadRawTracks(path);
    if (!raw.ok()) {
      std::fprintf(stderr, "skipping %s: %s\n", path.c_str(), raw.status().message().c_str());
      continue;
    }
    const psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
    if (!tracks.ok()) {
      std::fprintf(stderr, "skipping %s: %s\n", path.c_str(), tracks.status().message().c_str());
      continue;
    }
    psfm::Cameras start_cameras;
    psfm::Points4 start_points;
    if (!psfm::RunIncrementalInitialization({}, *tracks, &start_cameras, &start_points)
             .IsSolutionUsable()) {
      std::fprintf(stderr, "skipping %s: no initialization\n", path.c_str());
      continue;
    }
    std::vector<std::vector<double>> times(kNumGaugeVariants), ratios(kNumGaugeVariants);
    std::vector<psfm::BundleAdjustmentSummary> last(kNumGaugeVariants);
    for (int r = 0; r < repeats; ++r) {
      for (int v = 0; v < kNumGaugeVariants; ++v) {
        psfm::Cameras cameras = start_cameras;
        psfm::Points4 points = start_points;
        psfm::BundleAdjustmentOptions options = kGaugeVariants[v].Options();
        last[v] = psfm::RunBundleAdjustment(options, *tracks, &cameras, &points);
        times[v].push_back(last[v].time_s);
      }
      for (int v = 0; v < kNumGaugeVariants; ++v) ratios[v].push_back(times[v].back() / times[0].back());
    }
    for (int v = 0; v < kNumGaugeVariants; ++v) {
      const psfm::BundleAdjustmentSummary& s = last[v];
      std::printf("%s,%s,%d,%.4f,%.7f,%d %d,%.2f\n", relative, kGaugeVariants[v].name, s.iterations,
                  Median(times[v]), s.final_normalized_cost_px, s.reference_frames[0],
                  s.reference_frames[1], Median(ratios[v]));
    }
    std::fflush(stdout);
  }
  return 0;
}
