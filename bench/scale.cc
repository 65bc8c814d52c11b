// Time per iteration and peak memory against problem size, on synthetic scene
// (c), the ring: W tracks visible per frame, tracks seen in about 20 frames
// (num_tracks = observations / 20), 0.5 px noise. From the true cameras and
// points perturbed (1e-4 of each camera row's norm on its entries, 2 % of the
// ball's radius on points), a
// fixed number of iterations (tolerances 0), one thread:
//  * bundle adjustment: the ORTHO gauge on psfm's own iterative-Schur loop
//    (the gauge coarse preconditioner), which `auto` picks at these sizes;
//  * the bilinear method (Mahamud Table IV), without its reprojection-growth
//    safeguard.
// One size per process, so that the peak resident memory (getrusage) is that
// size's: scene, tracks and solver together. The time of one iteration is
// a Jacobian evaluation plus as many CG steps as the system's conditioning
// asks for (which depends on the geometry, not the size), so both are given
// per observation: Jacobian time per iteration, linear solver time per CG step. bench/scale.sh runs the sizes
// from 10^5 to 10^7 observations.
//
//   bench_scale --observations N [--iterations K] [--stage ba|bilinear] [--per-frame W]
//
// --per-frame W (default 1000): tracks visible per frame. Frames = N / W, so
// at a fixed W more observations mean more frames around the same ring, and
// each track (20 frames long) spans a smaller angle: 7.2° at 1000 frames,
// 0.72° at 10 000. A larger W keeps the frames, and so the geometry, as they are.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/bilinear/bilinear.h"
#include "psfm/synthetic/scenes.h"

using psfm_bench::PeakResidentMiB;
using psfm_bench::Since;

int main(int argc, char** argv) {
  long long observations = 1000000;
  int iterations = 3;
  std::string stage = "ba";
  int per_frame = 1000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--observations")) observations = std::atoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--iterations")) iterations = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--stage")) stage = argv[i + 1];
    else if (!std::strcmp(argv[i], "--per-frame")) per_frame = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (stage != "ba" && stage != "bilinear") {
    std::fprintf(stderr, "--stage must be ba or bilinear\n");
    return 2;
  }

  psfm::RingSceneOptions ring;
  ring.num_frames = static_cast<int>(observations / per_frame);
  ring.num_tracks = static_cast<int>(observations / 20);
  ring.visible_fraction = static_cast<double>(per_frame) / ring.num_tracks;
  ring.noise_px = 0.5;
  psfm_bench::RequireValid(ring, "ring scene");
  auto t0 = std::chrono::steady_clock::now();
  const psfm::SyntheticScene scene = psfm::MakeRingScene(ring, 1);
  const double generate_s = Since(t0);
  const double after_scene_mib = PeakResidentMiB();

  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;
  psfm::Cameras cameras = scene.cameras;
  for (psfm::Mat34& P : cameras) {
    for (int r = 0; r < 3; ++r) {
      const double scale = P.row(r).norm();
      for (int c = 0; c < 4; ++c) P(r, c) += 1e-4 * scale * gauss(rng);
    }
  }
  psfm::Points4 points(4, scene.points.cols());
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    points.col(j) << scene.points.col(j) + 0.02 * ring.ball_radius * psfm::Vec3(gauss(rng), gauss(rng), gauss(rng)),
        1.0;
  }

  int done = 0;
  double seconds = 0;
  double start_cost = 0, end_cost = 0;
  double setup = 0, jacobian_s = 0, linear_s = 0;
  long long inner = 0;  // CG iterations (bundle adjustment); per-point solves are fixed
  if (stage == "ba") {
    psfm::BundleAdjustmentOptions o;
    o.linear_solver = psfm::BundleLinearSolver::kIterativeSchur;
    o.max_iterations = iterations;
    o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 0;
    const psfm::BundleAdjustmentSummary s = psfm::RunBundleAdjustment(o, scene.tracks, &cameras, &points);
    done = s.iterations;
    // From record 0 on: without the set-up (for ORTHO, choosing the
    // reference pair), which is once per call.
    seconds = s.history.back().time_s - s.history.front().time_s;
    setup = s.history.front().time_s;
    inner = s.linear_solver_iterations;
    jacobian_s = s.jacobian_time_s;
    linear_s = s.linear_solver_time_s;
    start_cost = s.history.front().normalized_cost_px;
    end_cost = s.history.back().normalized_cost_px;
  } else {
    psfm::BilinearOptions o;
    o.max_iterations = iterations;
    o.function_tolerance = 0;
    // The iterations are timed, whatever they do: without the safeguard,
    // which stopped the run after one iteration from 3·10^6 observations on
    // (E falls, the reprojection error grows: docs/benchmarks.md, "Scale").
    o.max_reprojection_growth = std::numeric_limits<double>::infinity();
    const psfm::BilinearSummary s = psfm::RunBilinear(o, scene.tracks, &cameras, &points);
    done = s.iterations;
    seconds = s.history.back().time_s - s.history.front().time_s;
    setup = s.history.front().time_s;
    start_cost = s.history.front().normalized_cost_px;
    end_cost = s.history.back().normalized_cost_px;
  }
  std::printf("stage,observations,frames,tracks,iterations,s_per_iteration,us_per_observation_"
              "iteration,cg_per_iteration,jacobian_ns_per_observation,cg_ns_per_observation,setup_s,"
              "peak_mib,bytes_per_observation,scene_peak_mib,"
              "generate_s,start_cost_px,end_cost_px\n");
  const double peak = PeakResidentMiB();
  const double p = static_cast<double>(scene.tracks.num_observations());
  std::printf("%s,%lld,%d,%d,%d,%.4f,%.3f,%.1f,%.0f,%.0f,%.2f,%.1f,%.0f,%.1f,%.2f,%.4g,%.4g\n",
              stage.c_str(),
              static_cast<long long>(scene.tracks.num_observations()), ring.num_frames, ring.num_tracks,
              done, seconds / std::max(done, 1), 1e6 * seconds / std::max(done, 1) / p,
              static_cast<double>(inner) / std::max(done, 1),
              1e9 * jacobian_s / std::max(done, 1) / p,
              inner > 0 ? 1e9 * linear_s / static_cast<double>(inner) / p : 0.0, setup, peak,
              peak * 1048576.0 / p, after_scene_mib, generate_s, start_cost, end_cost);
  return 0;
}
