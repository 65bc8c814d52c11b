// Time per iteration of the bilinear method on synthetic scene (c):
//  - 192 frames x 2480 tracks, 1000 tracks visible per frame (192 000
//    observations: the size of Mahamud's teddy-bear sequence);
//  - 36 frames x 4983 tracks with the dinosaur's 9 % visibility.
// One and two threads; median of the per-iteration times over the run, and
// million observation-iterations per second. Conditioning and extrapolation
// are timed separately (on, as by default, and off: the paper's iteration).
//
// Each also with the portable kernels (PSFM_SIMD=portable) for the ratio.
//
//   bench_bilinear_speed [--iterations 30] [--repeats 3]
#include <algorithm>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/bilinear/bilinear.h"
#include "psfm/geometry/camera.h"
#include "psfm/synthetic/scenes.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 30, repeats = 3;
  psfm_bench::ParseIntFlags(argc, argv, {{"--iterations", &iterations}, {"--repeats", &repeats}});
  struct Case {
    const char* name;
    int frames, tracks;
    double visible;
  };
  const std::vector<Case> cases = {{"teddy-bear size", 192, 2480, 1000.0 / 2480},
                                   {"dinosaur size", 36, 4983, 0.0916}};
  struct Config {
    int threads;
    bool paper;
    bool portable;  // the portable kernels instead of AVX2 (PSFM_SIMD=portable)
  };
  std::vector<Config> configs;
  for (int threads : {1, 2}) {
    for (bool paper : {true, false}) {
      for (bool portable : {false, true}) configs.push_back({threads, paper, portable});
    }
  }
  std::printf("case,frames,tracks,observations,threads,variant,kernels,ms_per_iteration,Mobs_iter_per_s\n");
  for (const Case& c : cases) {
    psfm::RingSceneOptions options;
    options.num_frames = c.frames;
    options.num_tracks = c.tracks;
    options.visible_fraction = c.visible;
    options.noise_px = 0.5;
    const psfm::SyntheticScene scene = psfm::MakeRingScene(options, 1);
    // Every configuration once per round, rounds repeated: the least median
    // over the rounds, so that load from other processes, which only slows
    // runs down, touches all configurations alike.
    std::vector<double> best(configs.size(), 1e300);
    for (int round = 0; round < repeats; ++round) {
      for (std::size_t ci = 0; ci < configs.size(); ++ci) {
        const Config& config = configs[ci];
        if (config.portable) {
          setenv("PSFM_SIMD", "portable", 1);
        } else {
          unsetenv("PSFM_SIMD");
        }
        psfm::Cameras cameras = scene.cameras;
        psfm::Points4 points = psfm::HomogeneousPoints(scene.points);
        psfm::BilinearOptions bilinear;
        bilinear.max_iterations = iterations;
        bilinear.function_tolerance = 0;
        bilinear.num_threads = config.threads;
        bilinear.record_reprojection_errors = false;
        if (config.paper) {
          bilinear.conditioning_interval = 0;
          bilinear.extrapolation = false;
          bilinear.max_reprojection_growth = std::numeric_limits<double>::infinity();
        }
        std::vector<double> per_iteration;
        double last = 0;
        bilinear.callback = [&](const psfm::IterationRecord& r) {
          if (r.iteration > 0) per_iteration.push_back(1e3 * (r.time_s - last));
          last = r.time_s;
          return psfm::CallbackReturn::kContinue;
        };
        psfm::RunBilinear(bilinear, scene.tracks, &cameras, &points);
        best[ci] = std::min(best[ci], Median(per_iteration));
      }
    }
    unsetenv("PSFM_SIMD");
    for (std::size_t ci = 0; ci < configs.size(); ++ci) {
      const Config& config = configs[ci];
      const double p = static_cast<double>(scene.tracks.num_observations());
      std::printf("%s,%d,%d,%.0f,%d,%s,%s,%.3f,%.1f\n", c.name, c.frames, c.tracks, p,
                  config.threads, config.paper ? "paper" : "default",
                  config.portable ? "portable" : "avx2", best[ci], p / (best[ci] * 1e3));
    }
    std::fflush(stdout);
  }
  return 0;
}
