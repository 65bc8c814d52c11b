// Projective bundle adjustment: the four gauges reach one optimum (below the
// cost of the truth) on noisy synthetic scenes, ORTHO with the fewest
// parameters; options are checked; bad data fails without throwing; and on
// the Oxford house, from the incremental start, the published optimum.
#include "psfm/ba/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <random>
#include <string>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/track_io.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

constexpr Gauge kGauges[] = {Gauge::kOrtho, Gauge::kFree, Gauge::kNormalized, Gauge::kParfree};

// The truth disturbed in the Hartley coordinates of each frame (where camera
// entries are of comparable size) by `relative` of the camera's norm, and each
// point by `relative` of the scene's radius.
void PerturbedTruth(const SyntheticScene& scene, double relative, double radius, Cameras* cameras,
                    Points4* points) {
  std::normal_distribution<double> g;
  const HartleyNormalization n = HartleyNormalization::Compute(scene.tracks);
  cameras->resize(scene.cameras.size());
  for (FrameIndex f = 0; f < static_cast<FrameIndex>(scene.cameras.size()); ++f) {
    Mat34 M = NormalizedCamera(n.NormalizeCamera(f, scene.cameras[f]));
    for (int k = 0; k < 12; ++k) M.data()[k] += relative / std::sqrt(12.0) * g(testing::Rng());
    (*cameras)[f] = n.DenormalizeCamera(f, M);
  }
  Points3 X = scene.points;
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    for (int k = 0; k < 3; ++k) X(k, j) += relative * radius * g(testing::Rng());
  }
  *points = HomogeneousPoints(X);
}

double TruthCost(const SyntheticScene& scene) {
  return ReprojectionStats(scene.tracks, scene.cameras, HomogeneousPoints(scene.points))
      .normalized_cost_px;
}

BundleAdjustmentOptions Tight(Gauge gauge) {
  BundleAdjustmentOptions options;
  options.gauge = gauge;
  options.max_iterations = 500;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  return options;
}

struct GaugeRun {
  BundleAdjustmentSummary summary;
  double cost = 0;  // normalized, px, by ReprojectionStats of the output
};

GaugeRun Run(Gauge gauge, OrthoChart chart, BundleLinearSolver solver, const SyntheticScene& scene,
             const Cameras& cameras0, const Points4& points0) {
  Cameras cameras = cameras0;
  Points4 points = points0;
  GaugeRun run;
  BundleAdjustmentOptions options = Tight(gauge);
  options.ortho_chart = chart;
  options.linear_solver = solver;
  run.summary = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  run.cost = ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px;
  return run;
}

void ExpectOneOptimum(const SyntheticScene& scene, const Cameras& cameras, const Points4& points,
                      const char* name) {
  const double truth = TruthCost(scene);
  std::vector<GaugeRun> runs;
  struct Variant {
    Gauge gauge;
    OrthoChart chart;
    BundleLinearSolver solver;
  };
  // kOrtho on each of its charts, the default affine ones first, then every
  // gauge in psfm's own loop (iterative_schur with the gauge coarse space).
  constexpr BundleLinearSolver kAuto = BundleLinearSolver::kAuto;
  constexpr BundleLinearSolver kOwn = BundleLinearSolver::kIterativeSchur;
  for (Variant v : {Variant{Gauge::kOrtho, OrthoChart::kAffine, kAuto},
                    Variant{Gauge::kOrtho, OrthoChart::kSmooth, kAuto},
                    Variant{Gauge::kOrtho, OrthoChart::kPaper, kAuto}, Variant{Gauge::kFree, {}, kAuto},
                    Variant{Gauge::kNormalized, {}, kAuto}, Variant{Gauge::kParfree, {}, kAuto},
                    Variant{Gauge::kOrtho, OrthoChart::kAffine, kOwn}, Variant{Gauge::kFree, {}, kOwn},
                    Variant{Gauge::kNormalized, {}, kOwn}, Variant{Gauge::kParfree, {}, kOwn}}) {
    const Gauge gauge = v.gauge;
    runs.push_back(Run(gauge, v.chart, v.solver, scene, cameras, points));
    const BundleAdjustmentSummary& s = runs.back().summary;
    std::cout << name << " " << s.BriefReport() << " (" << ToString(s.linear_solver_used) << ", "
              << (s.preconditioner_used.empty() ? "direct" : s.preconditioner_used) << ")\n";
    if (v.solver == kOwn) {
      EXPECT_EQ(s.preconditioner_used, "gauge_coarse");
      EXPECT_TRUE(s.ceres_report.empty());
    }
    ASSERT_TRUE(s.IsSolutionUsable()) << ToString(gauge) << ": " << s.message;
    EXPECT_EQ(s.termination, Termination::kConverged) << ToString(gauge) << ": " << s.message;
    EXPECT_DOUBLE_EQ(s.final_normalized_cost_px, runs.back().cost);
    EXPECT_LE(runs.back().cost, truth) << ToString(gauge);
  }
  for (const GaugeRun& run : runs) {
    EXPECT_NEAR(run.cost, runs[0].cost, 1e-6 * runs[0].cost) << ToString(run.summary.gauge);
  }
  const int F = scene.tracks.num_frames(), N = scene.tracks.num_tracks();
  for (const GaugeRun& run : runs) {
    const int expected = run.summary.gauge == Gauge::kOrtho     ? 7 + 11 * (F - 2) + 3 * N
                         : run.summary.gauge == Gauge::kParfree ? 12 * (F - 1) + 3 * N
                                                                : 12 * F + 3 * N;
    EXPECT_EQ(run.summary.num_parameters, expected) << ToString(run.summary.gauge);
    if (run.summary.gauge != Gauge::kOrtho && runs[0].summary.gauge == Gauge::kOrtho) {
      EXPECT_LT(runs[0].summary.num_parameters, run.summary.num_parameters);
    }
  }
}


TEST(BundleAdjustment, GaugesReachOneOptimumOnBartoliScene) {
  BartoliSceneOptions options;
  options.num_views = 5;
  options.noise_px = 1.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const SyntheticScene scene = MakeBartoliScene(options, seed);
    Cameras cameras;
    Points4 points;
    PerturbedTruth(scene, 0.02, options.sphere_radius, &cameras, &points);
    ExpectOneOptimum(scene, cameras, points, "bartoli");
  }
}

TEST(BundleAdjustment, GaugesReachOneOptimumOnBartoliTwoViews) {
  BartoliSceneOptions options;
  options.num_views = 2;
  const SyntheticScene scene = MakeBartoliScene(options, 4);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.01, options.sphere_radius, &cameras, &points);
  ExpectOneOptimum(scene, cameras, points, "bartoli-2");
}

SyntheticScene Ring(double outlier_fraction = 0.0) {
  RingSceneOptions options;
  options.num_frames = 20;
  options.num_tracks = 300;
  options.visible_fraction = 0.3;
  options.noise_px = 0.5;
  options.outlier_fraction = outlier_fraction;
  return MakeRingScene(options, 7);
}

TEST(BundleAdjustment, GaugesReachOneOptimumOnRingWithMissingData) {
  const SyntheticScene scene = Ring();
  ASSERT_GT(scene.tracks.missing_fraction(), 0.5);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.03, 1.0, &cameras, &points);
  ExpectOneOptimum(scene, cameras, points, "ring");
}

TEST(BundleAdjustment, LinearSolversAndThreadsAgree) {
  const SyntheticScene scene = Ring();
  Cameras cameras0;
  Points4 points0;
  PerturbedTruth(scene, 0.02, 1.0, &cameras0, &points0);
  std::vector<double> costs;
  for (BundleLinearSolver solver : {BundleLinearSolver::kDenseSchur, BundleLinearSolver::kSparseSchur,
                                    BundleLinearSolver::kIterativeSchur}) {
    if (!IsAvailable(solver)) continue;
    for (int threads : {1, 2}) {
      Cameras cameras = cameras0;
      Points4 points = points0;
      BundleAdjustmentOptions options = Tight(Gauge::kParfree);
      options.linear_solver = solver;
      options.num_threads = threads;
      const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
      ASSERT_TRUE(s.IsSolutionUsable()) << ToString(solver) << ": " << s.message;
      costs.push_back(s.final_normalized_cost_px);
    }
  }
  ASSERT_GE(costs.size(), 4u);
  for (double c : costs) EXPECT_NEAR(c, costs[0], 1e-7 * costs[0]);
}

// Record 0 is the start, Ceres' cost never rises, and without a loss or extra
// residuals the normalized cost is √(cost / p) (cost = ½ Σ ‖r‖²).
TEST(BundleAdjustment, HistoryRecordsCeresCostAndNormalizedCost) {
  const SyntheticScene scene = Ring();
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.02, 1.0, &cameras, &points);
  const ErrorStats start = ReprojectionStats(scene.tracks, cameras, points);
  const BundleAdjustmentSummary s =
      RunBundleAdjustment(Tight(Gauge::kFree), scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  ASSERT_EQ(static_cast<int>(s.history.size()), s.iterations + 1);
  EXPECT_NEAR(s.history[0].normalized_cost_px, start.normalized_cost_px, 1e-9 * start.normalized_cost_px);
  EXPECT_NEAR(s.initial_normalized_cost_px, start.normalized_cost_px, 1e-12 * start.normalized_cost_px);
  EXPECT_DOUBLE_EQ(s.history[0].cost, s.initial_cost);
  EXPECT_DOUBLE_EQ(s.history.back().cost, s.final_cost);
  const double p = static_cast<double>(scene.tracks.num_observations());
  EXPECT_EQ(s.num_adjusted_observations, scene.tracks.num_observations());
  EXPECT_EQ(s.num_residuals, 2 * scene.tracks.num_observations());
  for (std::size_t k = 0; k < s.history.size(); ++k) {
    const IterationRecord& r = s.history[k];
    EXPECT_EQ(r.iteration, static_cast<int>(k));
    EXPECT_NEAR(r.normalized_cost_px, std::sqrt(r.cost / p), 1e-9 * r.normalized_cost_px) << k;
    EXPECT_LE(r.mean_error_px, r.max_error_px);
    if (k > 0) {
      EXPECT_LE(r.cost, s.history[k - 1].cost);
      EXPECT_GE(r.time_s, s.history[k - 1].time_s);
    }
  }
  EXPECT_NEAR(s.history.back().normalized_cost_px, s.final_normalized_cost_px,
              1e-9 * s.final_normalized_cost_px);

  // Without per-iteration errors only the first and last records carry them.
  PerturbedTruth(scene, 0.02, 1.0, &cameras, &points);
  BundleAdjustmentOptions options = Tight(Gauge::kFree);
  options.record_normalized_cost = false;
  const BundleAdjustmentSummary q = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  ASSERT_GE(q.history.size(), 3u);
  EXPECT_TRUE(std::isfinite(q.history.front().normalized_cost_px));
  EXPECT_TRUE(std::isnan(q.history[1].normalized_cost_px));
  EXPECT_NEAR(q.history.back().normalized_cost_px, q.final_normalized_cost_px,
              1e-9 * q.final_normalized_cost_px);
}

TEST(BundleAdjustment, CallbackStopsWithTheCurrentIterate) {
  const SyntheticScene scene = Ring();
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.05, 1.0, &cameras, &points);
  BundleAdjustmentOptions options = Tight(Gauge::kParfree);
  int calls = 0;
  options.callback = [&](const IterationRecord& r) {
    EXPECT_EQ(r.iteration, calls++);
    return r.iteration == 2 ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  EXPECT_EQ(s.termination, Termination::kUserStopped);
  EXPECT_TRUE(s.IsSolutionUsable());
  EXPECT_EQ(calls, 3);
  ASSERT_EQ(s.history.size(), 3u);
  EXPECT_LT(s.history[2].cost, s.history[0].cost);
  // The outputs are the iterate the callback saw last.
  EXPECT_NEAR(ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px,
              s.history[2].normalized_cost_px, 1e-9 * s.history[2].normalized_cost_px);

  // Stopping at the start runs no iteration and changes no projection.
  Cameras cameras2;
  Points4 points2;
  PerturbedTruth(scene, 0.05, 1.0, &cameras2, &points2);
  const double before = ReprojectionStats(scene.tracks, cameras2, points2).normalized_cost_px;
  options.callback = [](const IterationRecord&) { return CallbackReturn::kStop; };
  const BundleAdjustmentSummary s0 = RunBundleAdjustment(options, scene.tracks, &cameras2, &points2);
  EXPECT_EQ(s0.termination, Termination::kUserStopped);
  EXPECT_EQ(s0.history.size(), 1u);
  EXPECT_NEAR(s0.final_normalized_cost_px, before, 1e-9 * before);
}

// kFree, kNormalized and kParfree return in the projective frame of the start
// (the conditioning is undone): with no iteration the outputs are the inputs up
// to scale, and kParfree's reference camera never changes.
TEST(BundleAdjustment, ResultStaysInTheFrameOfTheStart) {
  const SyntheticScene scene = Ring();
  Cameras cameras0;
  Points4 points0;
  PerturbedTruth(scene, 0.02, 1.0, &cameras0, &points0);
  for (Gauge gauge : {Gauge::kFree, Gauge::kNormalized, Gauge::kParfree}) {
    Cameras cameras = cameras0;
    Points4 points = points0;
    BundleAdjustmentOptions options = Tight(gauge);
    options.max_iterations = 0;
    const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
    EXPECT_EQ(s.termination, Termination::kMaxIterations);
    for (std::size_t f = 0; f < cameras.size(); ++f) {
      EXPECT_THAT(cameras[f], testing::EqualsUpToScale(cameras0[f], 1e-12)) << ToString(gauge);
    }
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      EXPECT_THAT(points.col(j), testing::EqualsUpToScale(points0.col(j), 1e-12)) << ToString(gauge);
    }
  }
  Cameras cameras = cameras0;
  Points4 points = points0;
  BundleAdjustmentOptions options = Tight(Gauge::kParfree);
  options.reference_frames = {5, 6};
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.reference_frames[0], 5);
  EXPECT_THAT(cameras[5], testing::EqualsUpToScale(cameras0[5], 1e-12));
  EXPECT_THAT(cameras[6], ::testing::Not(testing::EqualsUpToScale(cameras0[6], 1e-6)));
}

// kOrtho: the reference pair (here given) is the one that shares the most
// tracks by default; its first camera is exactly [I | 0] in the Hartley
// coordinates of its frame.
TEST(BundleAdjustment, OrthoFixesTheFirstReferenceCamera) {
  const SyntheticScene scene = Ring();
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.02, 1.0, &cameras, &points);
  const BundleAdjustmentSummary automatic = [&] {
    Cameras c = cameras;
    Points4 p = points;
    return RunBundleAdjustment(Tight(Gauge::kOrtho), scene.tracks, &c, &p);
  }();
  ASSERT_TRUE(automatic.IsSolutionUsable()) << automatic.message;
  // Consecutive ring frames share the most tracks, but their canonical frame
  // leaves the far cameras nearly singular: a wider pair is chosen, and the
  // cameras' conditioning in it is reported.
  EXPECT_GT(automatic.reference_frames[1] - automatic.reference_frames[0], 1);
  EXPECT_GT(automatic.ortho_frame_score, 0.0);
  EXPECT_LE(automatic.ortho_frame_score, 1.0);
  // Every chart returns in Bartoli's canonical frame: [I | 0], and
  // [A | b] with bᵀA = 0 for the second camera.
  for (OrthoChart chart : {OrthoChart::kAffine, OrthoChart::kSmooth, OrthoChart::kPaper}) {
    BundleAdjustmentOptions options = Tight(Gauge::kOrtho);
    options.ortho_chart = chart;
    options.reference_frames = {3, 4};
    Cameras c = cameras;
    Points4 p = points;
    const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &c, &p);
    ASSERT_TRUE(s.IsSolutionUsable()) << ToString(chart) << ": " << s.message;
    EXPECT_EQ(s.reference_frames[0], 3);
    EXPECT_EQ(s.reference_frames[1], 4);
    const HartleyNormalization n = HartleyNormalization::Compute(scene.tracks);
    Mat34 canonic = Mat34::Zero();
    canonic.leftCols<3>().setIdentity();
    EXPECT_THAT(n.NormalizeCamera(3, c[3]), testing::EqualsUpToScale(canonic, 1e-12))
        << ToString(chart);
    const Mat34 second = n.NormalizeCamera(4, c[4]);
    const Vec3 b = second.col(3).normalized();
    EXPECT_LT((b.transpose() * second.leftCols<3>()).norm(), 1e-9 * second.leftCols<3>().norm())
        << ToString(chart);
    EXPECT_NEAR(s.final_normalized_cost_px, automatic.final_normalized_cost_px,
                1e-6 * automatic.final_normalized_cost_px)
        << ToString(chart);
  }
}

// A zero baseline between the pair sharing the most tracks: the ortho gauge
// cannot be fixed by it (BringToOrthoGauge refuses it), so another is used.
TEST(BundleAdjustment, OrthoSkipsAPairWithoutBaseline) {
  BartoliSceneOptions scene_options;
  scene_options.num_views = 4;
  const SyntheticScene scene = MakeBartoliScene(scene_options, 5);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.01, 1.0, &cameras, &points);
  // Frame 1 becomes a copy of frame 0: same camera, same observations.
  std::vector<Observation> obs;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame == 1) continue;
    obs.push_back(o);
    if (o.frame == 0) obs.push_back({o.x, o.y, 1, o.track});
  }
  const Tracks tracks(scene.tracks.num_frames(), scene.tracks.num_tracks(), obs);
  cameras[1] = cameras[0];
  const BundleAdjustmentSummary s = RunBundleAdjustment(Tight(Gauge::kOrtho), tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_FALSE(s.reference_frames[0] == 0 && s.reference_frames[1] == 1);
  Cameras free_cameras = cameras;
  Points4 free_points = points;
  const BundleAdjustmentSummary f =
      RunBundleAdjustment(Tight(Gauge::kParfree), tracks, &free_cameras, &free_points);
  EXPECT_NEAR(s.final_normalized_cost_px, f.final_normalized_cost_px,
              1e-6 * f.final_normalized_cost_px);
  // Given, the pair is not replaced.
  BundleAdjustmentOptions options = Tight(Gauge::kOrtho);
  options.reference_frames = {0, 1};
  const BundleAdjustmentSummary given = RunBundleAdjustment(options, tracks, &cameras, &points);
  EXPECT_EQ(given.termination, Termination::kFailed);
  EXPECT_THAT(given.message, HasSubstr("frames 0, 1"));
}

// Gross outliers: a robust loss keeps them from pulling the solution, which
// shows on the inliers' errors.
TEST(BundleAdjustment, RobustLossResistsOutliers) {
  const SyntheticScene scene = Ring(0.03);
  ASSERT_FALSE(scene.outliers.empty());
  Cameras cameras0;
  Points4 points0;
  PerturbedTruth(scene, 0.01, 1.0, &cameras0, &points0);
  auto inlier_rms = [&](RobustLoss loss) {
    Cameras cameras = cameras0;
    Points4 points = points0;
    BundleAdjustmentOptions options = Tight(Gauge::kParfree);
    options.loss = loss;
    options.loss_scale_px = 2.0;
    const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
    EXPECT_TRUE(s.IsSolutionUsable()) << s.message;
    double sum = 0;
    int n = 0;
    for (const Observation& o : scene.tracks.observations()) {
      if (std::binary_search(scene.outliers.begin(), scene.outliers.end(),
                             std::make_pair(o.frame, o.track))) {
        continue;
      }
      sum += ReprojectionResidual(o, cameras[o.frame], points.col(o.track)).squaredNorm();
      ++n;
    }
    return std::sqrt(sum / n);
  };
  const double none = inlier_rms(RobustLoss::kNone);
  const double huber = inlier_rms(RobustLoss::kHuber);
  const double cauchy = inlier_rms(RobustLoss::kCauchy);
  std::cout << "inlier rms: none " << none << " huber " << huber << " cauchy " << cauchy << " px\n";
  EXPECT_LT(huber, 0.8 * none);
  EXPECT_LT(cauchy, 0.8 * none);
  EXPECT_LT(cauchy, 1.0);  // 0.5 px noise: near the noise, far from the 50 px outliers
}

TEST(BundleAdjustment, TracksWithoutPointOrSecondViewAreLeftOut) {
  const SyntheticScene scene = Ring();
  Cameras cameras0;
  Points4 points0;
  PerturbedTruth(scene, 0.02, 1.0, &cameras0, &points0);
  // One more track, seen once.
  std::vector<Observation> obs(scene.tracks.observations().begin(), scene.tracks.observations().end());
  const TrackIndex extra = scene.tracks.num_tracks();
  obs.push_back({100.0, 200.0, 3, extra});
  const Tracks tracks(scene.tracks.num_frames(), extra + 1, obs);
  points0.conservativeResize(4, extra + 1);
  points0.col(extra) = Vec4(0.1, 0.2, 0.3, 1.0);
  points0.col(0).setConstant(std::numeric_limits<double>::quiet_NaN());
  points0.col(1).setZero();
  for (Gauge gauge : kGauges) {
    Cameras cameras = cameras0;
    Points4 points = points0;
    const BundleAdjustmentSummary s = RunBundleAdjustment(Tight(gauge), tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << ToString(gauge) << ": " << s.message;
    EXPECT_EQ(s.tracks_nonfinite, 2);
    EXPECT_EQ(s.tracks_single_view, 1);
    EXPECT_EQ(s.tracks_at_infinity, 0);
    EXPECT_EQ(s.num_adjusted_tracks, extra + 1 - 3);
    EXPECT_EQ(s.observations_left_out, 1 + tracks.track_length(0) + tracks.track_length(1));
    EXPECT_EQ(s.num_adjusted_observations + s.observations_left_out, tracks.num_observations());
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_EQ(s.warnings[0].code, "tracks_left_out");
    // Left-out points come back as given (kOrtho: moved to its frame); the
    // whole-input figures count them (infinite with a NaN point), the history
    // only the adjusted observations.
    EXPECT_TRUE(points.col(0).hasNaN());
    EXPECT_TRUE(points.col(1).isZero(0.0));
    if (gauge == Gauge::kOrtho) {
      EXPECT_TRUE(points.col(extra).allFinite());
    } else {
      EXPECT_EQ(points.col(extra), points0.col(extra));
    }
    EXPECT_TRUE(std::isinf(s.final_normalized_cost_px));
    EXPECT_GT(s.final_stats.invalid, 0);
    EXPECT_TRUE(std::isfinite(s.history.back().normalized_cost_px));
    EXPECT_LT(s.history.back().normalized_cost_px, TruthCost(scene));
  }
}

TEST(BundleAdjustment, BadDataFailsWithoutThrowing) {
  const SyntheticScene scene = Ring();
  Cameras cameras0;
  Points4 points0;
  PerturbedTruth(scene, 0.02, 1.0, &cameras0, &points0);
  for (Gauge gauge : kGauges) {
    Cameras cameras = cameras0;
    cameras[4](1, 2) = std::numeric_limits<double>::infinity();
    Points4 points = points0;
    BundleAdjustmentSummary s;
    ASSERT_NO_THROW(s = RunBundleAdjustment(Tight(gauge), scene.tracks, &cameras, &points));
    EXPECT_EQ(s.termination, Termination::kFailed);
    EXPECT_FALSE(s.IsSolutionUsable());
    EXPECT_THAT(s.message, HasSubstr("frame 4"));
    EXPECT_THAT(s.message, HasSubstr("not finite"));
    EXPECT_TRUE(std::isinf(cameras[4](1, 2)));  // outputs left as given
    EXPECT_EQ(points, points0);

    cameras = cameras0;
    points.setConstant(std::numeric_limits<double>::quiet_NaN());
    ASSERT_NO_THROW(s = RunBundleAdjustment(Tight(gauge), scene.tracks, &cameras, &points));
    EXPECT_EQ(s.termination, Termination::kFailed);
    EXPECT_THAT(s.message, HasSubstr("at least 2 frames"));
    EXPECT_EQ(s.tracks_nonfinite, scene.tracks.num_tracks());
  }
  // A reference frame without adjusted observations.
  Cameras cameras = cameras0;
  Points4 points = points0;
  for (const Observation& o : scene.tracks.frame_observations(2)) {
    points.col(o.track).setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  BundleAdjustmentOptions options = Tight(Gauge::kParfree);
  options.reference_frames = {2, 3};
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  EXPECT_EQ(s.termination, Termination::kFailed);
  EXPECT_THAT(s.message, HasSubstr("reference frame 2"));
}

TEST(BundleAdjustment, OptionsCheckRejectsBadValues) {
  std::string why;
  EXPECT_TRUE(BundleAdjustmentOptions().Check(&why)) << why;
  auto rejects = [](auto change, const char* what) {
    BundleAdjustmentOptions options;
    change(options);
    std::string why;
    EXPECT_FALSE(options.Check(&why)) << what;
    EXPECT_THAT(why, HasSubstr(what));
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  rejects([](auto& o) { o.num_threads = 0; }, "num_threads");
  rejects([](auto& o) { o.ortho_chart = static_cast<OrthoChart>(7); }, "ortho chart");
  rejects([](auto& o) { o.max_iterations = -1; }, "max_iterations");
  rejects([&](auto& o) { o.function_tolerance = nan; }, "function_tolerance");
  rejects([](auto& o) { o.function_tolerance = -1e-3; }, "function_tolerance");
  rejects([&](auto& o) { o.gradient_tolerance = inf; }, "gradient_tolerance");
  rejects([](auto& o) { o.parameter_tolerance = -1; }, "parameter_tolerance");
  rejects([](auto& o) { o.loss_scale_px = 0; }, "loss_scale_px");
  rejects([&](auto& o) { o.loss_scale_px = nan; }, "loss_scale_px");
  rejects([](auto& o) { o.normalization_weight = -1; }, "normalization_weight");
  rejects([](auto& o) { o.reference_frames = {2, 2}; }, "reference_frames");
  rejects([](auto& o) { o.reference_frames = {-1, 3}; }, "reference_frames");
  rejects([](auto& o) { o.gauge = static_cast<Gauge>(17); }, "gauge");
  rejects([](auto& o) { o.loss = static_cast<RobustLoss>(9); }, "loss");
  rejects([](auto& o) { o.linear_solver = static_cast<BundleLinearSolver>(9); }, "linear solver");
  if (!IsAvailable(BundleLinearSolver::kSparseSchur)) {
    rejects([](auto& o) { o.linear_solver = BundleLinearSolver::kSparseSchur; }, "SuiteSparse");
  }
  // RunBundleAdjustment refuses options that fail Check: misuse, not data.
  const SyntheticScene scene = Ring();
  Cameras cameras = scene.cameras;
  Points4 points = HomogeneousPoints(scene.points);
  BundleAdjustmentOptions bad;
  bad.num_threads = 0;
  EXPECT_THROW(RunBundleAdjustment(bad, scene.tracks, &cameras, &points), UsageError);
  Points4 short_points = points.leftCols(10);
  EXPECT_THROW(RunBundleAdjustment({}, scene.tracks, &cameras, &short_points), UsageError);
}

TEST(BundleAdjustment, NamesRoundTrip) {
  for (Gauge g : kGauges) {
    Gauge parsed = Gauge::kFree;
    ASSERT_TRUE(ParseGauge(ToString(g), &parsed));
    EXPECT_EQ(parsed, g);
  }
  Gauge untouched = Gauge::kParfree;
  EXPECT_FALSE(ParseGauge("minimal", &untouched));
  EXPECT_EQ(untouched, Gauge::kParfree);
  for (BundleLinearSolver s : {BundleLinearSolver::kDenseSchur, BundleLinearSolver::kSparseSchur,
                               BundleLinearSolver::kIterativeSchur}) {
    BundleLinearSolver parsed = BundleLinearSolver::kDenseSchur;
    ASSERT_TRUE(ParseBundleLinearSolver(ToString(s), &parsed));
    EXPECT_EQ(parsed, s);
  }
  for (RobustLoss l : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    RobustLoss parsed = RobustLoss::kNone;
    ASSERT_TRUE(ParseRobustLoss(ToString(l), &parsed));
    EXPECT_EQ(parsed, l);
  }
  for (OrthoChart c : {OrthoChart::kAffine, OrthoChart::kSmooth, OrthoChart::kPaper}) {
    OrthoChart parsed = OrthoChart::kPaper;
    ASSERT_TRUE(ParseOrthoChart(ToString(c), &parsed));
    EXPECT_EQ(parsed, c);
  }
  EXPECT_EQ(BundleAdjustmentOptions().gauge, Gauge::kOrtho);
  EXPECT_EQ(BundleAdjustmentOptions().ortho_chart, OrthoChart::kAffine);
  EXPECT_EQ(DefaultBundleLinearSolver(), BundleLinearSolver::kAuto);
}

// kAuto: long tracks (a tracked video) make the Schur complement dear to form,
// so conjugate gradients; short ones a direct factorization, dense while the
// reduced camera system is small.
TEST(BundleAdjustment, AutomaticLinearSolverFollowsTheVisibility) {
  EXPECT_EQ(ChooseBundleLinearSolver(192, std::vector<int>(2480, 77)), BundleLinearSolver::kIterativeSchur);
  EXPECT_EQ(ChooseBundleLinearSolver(49, std::vector<int>(7776, 4)), BundleLinearSolver::kDenseSchur);
  EXPECT_EQ(ChooseBundleLinearSolver(36, std::vector<int>(319, 8)), BundleLinearSolver::kDenseSchur);
  EXPECT_EQ(ChooseBundleLinearSolver(1000, std::vector<int>(50000, 4)),
            IsAvailable(BundleLinearSolver::kSparseSchur) ? BundleLinearSolver::kSparseSchur
                                                          : BundleLinearSolver::kIterativeSchur);
  // And a run says what it used.
  BartoliSceneOptions o;
  o.num_views = 5;
  const SyntheticScene scene = MakeBartoliScene(o, 2);
  Cameras cameras = scene.cameras;
  Points4 points = HomogeneousPoints(scene.points);
  BundleAdjustmentOptions options;
  options.gauge = Gauge::kFree;
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.linear_solver_used, BundleLinearSolver::kDenseSchur);
  EXPECT_FALSE(s.ceres_report.empty());
}

// Real sets from the incremental initializer: every gauge reaches the best
// known optimum within 0.1 % (normalized cost, Hong et al. 2016, Table 7).
struct RealSet {
  const char* path;
  double optimum;  // px
};

class BundleAdjustmentRealData : public ::testing::TestWithParam<RealSet> {};

TEST_P(BundleAdjustmentRealData, ReachesThePublishedOptimum) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.path);
  Result<Tracks> tracks = testing::ReadSharedTracks(set.path);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Cameras cameras0;
  Points4 points0;
  const IncrementalInitializationSummary init =
      RunIncrementalInitialization({}, *tracks, &cameras0, &points0);
  ASSERT_TRUE(init.IsSolutionUsable()) << init.message;
  for (Gauge gauge : kGauges) {
    Cameras cameras = cameras0;
    Points4 points = points0;
    BundleAdjustmentOptions options;  // the defaults, but for the gauge
    options.gauge = gauge;
    const BundleAdjustmentSummary s = RunBundleAdjustment(options, *tracks, &cameras, &points);
    std::printf("%s: %s; final %.7f px\n", set.path, s.BriefReport().c_str(),
                s.final_normalized_cost_px);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    EXPECT_EQ(s.termination, Termination::kConverged) << s.message;
    EXPECT_NEAR(s.final_normalized_cost_px, set.optimum, 1e-3 * set.optimum) << ToString(gauge);
    EXPECT_EQ(s.final_stats.count, tracks->num_observations());
    EXPECT_EQ(s.final_stats.invalid, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sets, BundleAdjustmentRealData,
    ::testing::Values(RealSet{"oxford_house/house.measurements.txt", 0.441660},
                      RealSet{"oxford_corridor/corridor.measurements.txt", 0.272462},
                      RealSet{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.114493}),
    [](const auto& info) {
      std::string name = info.param.path;
      name = name.substr(name.find('/') + 1);
      name = name.substr(0, name.find('.'));
      return name;
    });

}  // namespace
}  // namespace psfm
