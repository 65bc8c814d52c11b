// What the Hartley normalization costs against a whole run, from tracks:
// HartleyNormalization::Compute, Compute + Apply (the normalized copy the
// factorizations and initializations work on), and Reconstruct with the
// default options, on a ring sequence (docs/architecture.md, "Hartley
// normalization": why the pipeline does not hand one normalization down).
//
//   bench_normalization [--frames F] [--per-frame W] [--repeats R]
//
// Prints one CSV header and one row; times in seconds, the normalization's
// averaged over R repetitions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_support.h"
#include "psfm/geometry/normalization.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

using psfm_bench::Since;

int main(int argc, char** argv) {
  int frames = 200, per_frame = 150, repeats = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&] { return psfm_bench::FlagValue(argc, argv, &i); };
    if (a == "--frames") frames = std::atoi(value());
    else if (a == "--per-frame") per_frame = std::atoi(value());
    else if (a == "--repeats") repeats = std::max(1, std::atoi(value()));
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  psfm::RingSceneOptions ring;
  ring.num_frames = frames;
  ring.num_tracks = frames * per_frame / 20;  // tracks about 20 frames long
  ring.visible_fraction = static_cast<double>(per_frame) / ring.num_tracks;
  ring.noise_px = 1.0;
  ring.visibility = psfm::RingVisibility::kTrackerLifetime;
  psfm_bench::RequireValid(ring, "ring scene");
  const psfm::Tracks tracks = psfm::MakeRingScene(ring, 1).tracks;

  double checksum = 0.0;  // keeps the repetitions from being optimized away
  auto t = std::chrono::steady_clock::now();
  for (int k = 0; k < repeats; ++k) {
    checksum += psfm::HartleyNormalization::Compute(tracks).transform(0)(0, 0);
  }
  const double compute_s = Since(t) / repeats;
  t = std::chrono::steady_clock::now();
  for (int k = 0; k < repeats; ++k) {
    const psfm::HartleyNormalization n = psfm::HartleyNormalization::Compute(tracks);
    checksum += n.Apply(tracks).observations().front().x;
  }
  const double apply_s = Since(t) / repeats;
  t = std::chrono::steady_clock::now();
  psfm::Reconstruction result;
  const psfm::ReconstructionSummary summary =
      psfm::Reconstruct(psfm::ReconstructionOptions(), tracks, &result);
  const double reconstruct_s = Since(t);
  std::printf("frames,observations,compute_s,compute_apply_s,reconstruct_s,success,checksum\n");
  std::printf("%d,%lld,%.6f,%.6f,%.3f,%d,%g\n", frames,
              static_cast<long long>(tracks.num_observations()), compute_s, apply_s,
              reconstruct_s, summary.success ? 1 : 0, checksum);
  return 0;
}
