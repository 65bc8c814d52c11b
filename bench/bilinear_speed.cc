// Time per iteration of the bilinear method on synthetic scene (c):
//  - 192 frames x 2480 tracks, 1000 tracks visible per frame (192 000
//    observations: the size of Mahamud's teddy-bear sequence);
//  - 36 frames x 4983 tracks with the dinosaur's 9 % visibility.
// One and two threads; median of the per-iteration times over the run, and
// million observation-iterations per second. Conditioning and extrapolation
// are timed separately (on, as by default, and off: the paper's iteration).
//
//   bench_bilinear_speed [--iterations 30]
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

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
  int iterations = 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--iterations") iterations = std::atoi(argv[i + 1]);
  }
  struct Case {
    const char* name;
    int frames, tracks;
    double visible;
  };
  const std::vector<Case> cases = {{"teddy-bear size", 192, 2480, 1000.0 / 2480},
                                   {"dinosaur size", 36, 4983, 0.0916}};
  std::printf("case,frames,tracks,observations,threads,variant,ms_per_iteration,Mobs_iter_per_s\n");
  for (const Case& c : cases) {
    psfm::RingSceneOptions options;
    options.num_frames = c.frames;
    options.num_tracks = c.tracks;
    options.visible_fraction = c.visible;
    options.noise_px = 0.5;
    const psfm::SyntheticScene scene = psfm::MakeRingScene(options, 1);
    for (int threads : {1, 2}) {
      for (bool paper : {true, false}) {
        psfm::Cameras cameras = scene.cameras;
        psfm::Points4 points = psfm::HomogeneousPoints(scene.points);
        psfm::BilinearOptions bilinear;
        bilinear.max_iterations = iterations;
        bilinear.function_tolerance = 0;
        bilinear.num_threads = threads;
        bilinear.record_reprojection_errors = false;
        if (paper) {
          bilinear.conditioning_interval = 0;
          bilinear.extrapolation = false;
        }
        std::vector<double> per_iteration;
        double last = 0;
        bilinear.callback = [&](const psfm::IterationRecord& r) {
          if (r.iteration > 0) per_iteration.push_back(1e3 * (r.time_s - last));
          last = r.time_s;
          return psfm::CallbackReturn::kContinue;
        };
        psfm::RunBilinear(bilinear, scene.tracks, &cameras, &points);
        const double ms = Median(per_iteration);
        const double p = static_cast<double>(scene.tracks.num_observations());
        std::printf("%s,%d,%d,%.0f,%d,%s,%.3f,%.1f\n", c.name, c.frames, c.tracks, p, threads,
                    paper ? "paper" : "default", ms, p / (ms * 1e3));
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
