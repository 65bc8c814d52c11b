// Where a bundle adjustment iteration with per-frame lenses spends its time
// (docs/distortion.md, "Cost per iteration"): a lifetime ring of F frames
// (1000 tracks a frame, each seen in 20) seen through one lens (k1 −0.2),
// started at the truth with the cameras disturbed and k1 at −0.19, then
// 5 iterations of psfm's own loop (iterative Schur, gauge coarse space per
// 20 frames, 2 embedded point iterations) three ways: the pinhole model on
// the distorted tracks, the lenses held, the lenses fitted per frame.
// Prints the solver's time split and its conjugate-gradient steps.
//
//   bench_lens_iterations [--frames F]   (default 1000: 10⁶ observations)
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/synthetic/scenes.h"

int main(int argc, char** argv) {
  int frames = 1000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_lens_iterations [--frames F]\n");
      return 2;
    }
  }
  psfm::RingSceneOptions ring;
  ring.num_frames = frames;
  ring.num_tracks = frames * 50;
  ring.visible_fraction = 1000.0 / ring.num_tracks;
  ring.ring_radius = 2.2;
  ring.focal_px = 900;
  ring.visibility = psfm::RingVisibility::kTrackerLifetime;
  psfm_bench::RequireValid(ring, "ring scene");
  const std::vector<psfm::RadialDistortion> lenses(
      static_cast<std::size_t>(frames), psfm::ImageLens(ring.image_size, ring.image_size, -0.2, 0.0));
  const psfm::SyntheticScene scene = psfm::WithLenses(psfm::MakeRingScene(ring, 1), lenses, 1);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gaussian;
  const psfm::HartleyNormalization n = psfm::HartleyNormalization::Compute(scene.tracks);
  psfm::Cameras start(static_cast<std::size_t>(frames));
  for (psfm::FrameIndex f = 0; f < frames; ++f) {
    psfm::Mat34 M = psfm::NormalizedCamera(n.NormalizeCamera(f, scene.cameras[f]));
    for (int k = 0; k < 12; ++k) M.data()[k] += 1e-4 * gaussian(rng);
    start[f] = n.DenormalizeCamera(f, M);
  }
  std::printf("model,iterations,solver_s,jacobian_s,residual_s,linear_s,cg_steps,s_per_iteration,"
              "preconditioner\n");
  const char* names[3] = {"pinhole", "held", "per-frame"};
  for (int mode = 0; mode < 3; ++mode) {
    psfm::BundleAdjustmentOptions o;
    o.max_iterations = 5;
    o.function_tolerance = 0;
    o.coarse_segment_frames = 20;
    o.embedded_point_iterations = 2;
    o.linear_solver = psfm::BundleLinearSolver::kIterativeSchur;
    psfm::Cameras cameras = start;
    psfm::Points4 points = psfm::HomogeneousPoints(scene.points);
    std::vector<psfm::RadialDistortion> l = lenses;
    for (psfm::RadialDistortion& lens : l) lens.k1 = -0.19;
    psfm::BundleAdjustmentSummary r;
    if (mode == 0) {
      r = psfm::RunBundleAdjustment(o, scene.tracks, &cameras, &points);
    } else {
      o.distortion = mode == 1 ? psfm::DistortionModel::kNone : psfm::DistortionModel::kPerFrame;
      r = psfm::RunBundleAdjustment(o, scene.tracks, &cameras, &points, &l);
    }
    std::printf("%s,%d,%.3f,%.3f,%.3f,%.3f,%d,%.4f,%s\n", names[mode], r.iterations, r.solver_time_s,
                r.jacobian_time_s, r.residual_time_s, r.linear_solver_time_s,
                r.linear_solver_iterations, r.iterations > 0 ? r.solver_time_s / r.iterations : 0.0,
                r.preconditioner_used.c_str());
  }
  return 0;
}
