// Bundle adjustment speed against what a Ceres user would write first:
// autodiff reprojection residuals in pixels, the 12 entries of every camera
// free, points on ceres::SphereManifold<4>, Levenberg–Marquardt with each of
// Ceres' Schur solvers (ITERATIVE_SCHUR with the Schur-Jacobi
// preconditioner, DENSE_SCHUR, SPARSE_SCHUR). Then psfm's bundle adjustment
// on the same start, per gauge and linear solver, and with its own choice.
// psfm's iterative_schur runs both ways: its own loop with the gauge coarse
// space (the default) and Ceres' with block Jacobi. Both from the same start (psfm's incremental initialization), a fixed
// number of iterations (all tolerances 0), one
// thread; seconds per LM iteration (Ceres' total solve time over its
// iterations). Problems: synthetic ring scene (c) 192 frames × 2480 tracks,
// 1000 visible per frame (192 000 observations), and the BAL Ladybug 49 set
// when ../shared/data is there.
//
//   bench_ba_speed [--iterations 5] [--data DIR] [--small]
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/validation.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/track_io.h"
#include "psfm/synthetic/scenes.h"

#include "gauge_variants.h"

namespace {

char g_breakdown[128];  // of the last naive run: Jacobian s, linear solver s, its iterations

// The first thing one writes: pixels, cameras as 12 row-major entries.
struct NaiveResidual {
  NaiveResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* m, const T* P, T* r) const {
    const T u = m[0] * P[0] + m[1] * P[1] + m[2] * P[2] + m[3] * P[3];
    const T v = m[4] * P[0] + m[5] * P[1] + m[6] * P[2] + m[7] * P[3];
    const T w = m[8] * P[0] + m[9] * P[1] + m[10] * P[2] + m[11] * P[3];
    r[0] = u / w - x;
    r[1] = v / w - y;
    return true;
  }
  double x, y;
};

double NaiveSecondsPerIteration(const psfm::Tracks& tracks, const psfm::Cameras& cameras,
                                const psfm::Points4& points, ceres::LinearSolverType solver,
                                int iterations, double* final_cost) {
  std::vector<std::array<double, 12>> m(cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) m[i][4 * r + c] = cameras[i](r, c);
    }
  }
  std::vector<std::array<double, 4>> P(points.cols());
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    const psfm::Vec4 p = points.col(j).normalized();
    for (int a = 0; a < 4; ++a) P[j][a] = p(a);
  }
  ceres::Problem problem;
  for (const psfm::Observation& o : tracks.observations()) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<NaiveResidual, 2, 12, 4>(
                                 new NaiveResidual(o.x, o.y)),
                             nullptr, m[o.frame].data(), P[o.track].data());
  }
  for (auto& p : P) problem.SetManifold(p.data(), new ceres::SphereManifold<4>());
  ceres::Solver::Options options;
  options.linear_solver_type = solver;
  if (solver == ceres::ITERATIVE_SCHUR) options.preconditioner_type = ceres::SCHUR_JACOBI;
  options.max_num_iterations = iterations;
  options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 0;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (std::getenv("PSFM_BENCH_CERES_REPORT")) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  *final_cost = std::sqrt(2 * summary.final_cost / (2.0 * tracks.num_observations()));
  int linear_iterations = 0;
  for (const ceres::IterationSummary& it : summary.iterations) linear_iterations += it.linear_solver_iterations;
  std::snprintf(g_breakdown, sizeof g_breakdown, "%.4f,%.4f,%d", summary.jacobian_evaluation_time_in_seconds,
                summary.linear_solver_time_in_seconds, linear_iterations);
  return summary.total_time_in_seconds / std::max(1, summary.num_successful_steps + summary.num_unsuccessful_steps);
}

void Run(const char* name, const psfm::Tracks& tracks, const psfm::Cameras& cameras,
         const psfm::Points4& points, int iterations) {
  std::printf("%s: %d frames, %d tracks, %lld observations\n", name, tracks.num_frames(),
              tracks.num_tracks(), static_cast<long long>(tracks.num_observations()));
  std::printf("implementation,gauge,linear_solver,s_per_iteration,iterations,jacobian_s,linear_solver_s,linear_iterations,final_normalized_px\n");
  const std::pair<ceres::LinearSolverType, const char*> naive[] = {
      {ceres::ITERATIVE_SCHUR, "iterative_schur"},
      {ceres::DENSE_SCHUR, "dense_schur"},
      {ceres::SPARSE_SCHUR, "sparse_schur"}};
  for (const auto& [solver, solver_name] : naive) {
    if (solver == ceres::DENSE_SCHUR && tracks.num_frames() > 400) continue;
    double cost = 0;
    const double s = NaiveSecondsPerIteration(tracks, cameras, points, solver, iterations, &cost);
    std::printf("ceres-autodiff-free,free,%s,%.4f,%d,%s,%.6f\n", solver_name, s, iterations, g_breakdown, cost);
    std::fflush(stdout);
  }
  for (const psfm_bench::GaugeVariant& v : psfm_bench::kGaugeVariants) {
    // -1: the automatic choice; 3: iterative_schur with Ceres' block Jacobi
    // instead of psfm's loop and its gauge coarse space.
    for (int solver = -1; solver < 4; ++solver) {
      psfm::BundleAdjustmentOptions options = v.Options();
      if (solver >= 0) options.linear_solver = static_cast<psfm::BundleLinearSolver>(std::min(solver, 2));
      if (solver == 3) options.iterative_preconditioner = psfm::IterativePreconditioner::kJacobi;
      if (!psfm::IsAvailable(options.linear_solver)) continue;
      if (options.linear_solver == psfm::BundleLinearSolver::kDenseSchur && tracks.num_frames() > 400) continue;
      options.max_iterations = iterations;
      options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 0;
      options.record_normalized_cost = false;
      psfm::Cameras c = cameras;
      psfm::Points4 p = points;
      const psfm::BundleAdjustmentSummary s = psfm::RunBundleAdjustment(options, tracks, &c, &p);
      const std::string solver_name =
          std::string(psfm::ToString(s.linear_solver_used)) +
          (s.preconditioner_used.empty() ? "" : "/" + s.preconditioner_used);
      std::printf("psfm,%s,%s%s,%.4f,%d,%.4f,%.4f,%d,%.6f%s\n", v.name,
                  solver < 0 ? "auto=" : "", solver_name.c_str(),
                  s.solver_time_s / std::max(1, s.iterations), s.iterations, s.jacobian_time_s,
                  s.linear_solver_time_s, s.linear_solver_iterations, s.final_normalized_cost_px, s.IsSolutionUsable() ? "" : (" FAILED: " + s.message).c_str());
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  psfm_bench::QuietCeresLogging(argv[0]);
  int iterations = 5;
  std::string data = "../shared/data";
  bool small = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    if (a == "--small") small = true;
  }
  {
    psfm::RingSceneOptions ring;
    ring.num_frames = small ? 48 : 192;
    ring.num_tracks = small ? 620 : 2480;
    ring.visible_fraction = 1000.0 / 2480;
    ring.noise_px = 0.5;
    const psfm::SyntheticScene scene = psfm::MakeRingScene(ring, 1);
    // The start a user gets from psfm's initializer (realistic, about 0.5–1 px away).
    psfm::Cameras cameras;
    psfm::Points4 points;
    psfm::RunIncrementalInitialization({}, scene.tracks, &cameras, &points);
    Run(small ? "ring scene (c), 48 x 620" : "ring scene (c), teddy-bear size", scene.tracks, cameras,
        points, iterations);
  }
  const std::string ladybug = data + "/bal_ladybug49/problem-49-7776-pre.txt.bz2";
  psfm::Result<psfm::RawTracks> raw = psfm::io::ReadRawTracks(ladybug);
  if (raw.ok()) {
    psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
    if (tracks.ok()) tracks = psfm::UndistortByTheirLenses(*tracks);
    if (tracks.ok()) {
      psfm::Cameras cameras;
      psfm::Points4 points;
      psfm::RunIncrementalInitialization({}, *tracks, &cameras, &points);
      Run("BAL Ladybug 49 (undistorted, incremental start)", *tracks, cameras, points, iterations);
    }
  }
  return 0;
}
