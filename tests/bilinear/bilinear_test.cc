#include "psfm/bilinear/bilinear.h"

#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/synthetic/scenes.h"
#include "bilinear/bilinear_kernels.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

SyntheticScene Ring(std::uint64_t seed, double noise_px, int frames = 20, int tracks = 300) {
  RingSceneOptions options;
  options.num_frames = frames;
  options.num_tracks = tracks;
  options.visible_fraction = 0.3;
  options.noise_px = noise_px;
  return MakeRingScene(options, seed);
}

// The truth disturbed: every camera and point entry moved by `relative` of its size.
void PerturbedTruth(const SyntheticScene& scene, double relative, Cameras* cameras, Points4* points) {
  std::normal_distribution<double> g;
  *cameras = scene.cameras;
  for (Mat34& M : *cameras) {
    const double scale = M.norm() / std::sqrt(12.0);
    for (int k = 0; k < 12; ++k) M.data()[k] += relative * scale * g(testing::Rng());
  }
  *points = HomogeneousPoints(scene.points);
  for (Eigen::Index j = 0; j < points->cols(); ++j) {
    const double scale = points->col(j).norm() / 2;
    for (int k = 0; k < 4; ++k) (*points)(k, j) += relative * scale * g(testing::Rng());
  }
}

TEST(Bilinear, ErrorNeverIncreasesWithoutConditioning) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const SyntheticScene scene = Ring(seed, 1.0);
    Cameras cameras;
    Points4 points;
    PerturbedTruth(scene, 0.05, &cameras, &points);
    BilinearOptions options;
    options.max_iterations = 40;
    options.function_tolerance = 0;
    options.conditioning_interval = 0;
    options.extrapolation = seed % 2 == 0;
    options.record_half_steps = true;
    options.record_reprojection_errors = false;
    const BilinearSummary s = RunBilinear(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    ASSERT_EQ(s.start_costs.size(), static_cast<std::size_t>(s.iterations));
    for (int k = 1; k <= s.iterations; ++k) {
      const double tol = 1e-12 * s.history[k - 1].cost;
      ASSERT_LE(s.camera_step_costs[k - 1], s.start_costs[k - 1] + tol) << seed << " " << k;
      ASSERT_LE(s.history[k].cost, s.camera_step_costs[k - 1] + tol) << seed << " " << k;
      ASSERT_LE(s.history[k].cost, s.history[k - 1].cost + tol) << seed << " " << k;
    }
  }
}

TEST(Bilinear, EachStepDecreasesErrorWithConditioning) {
  const SyntheticScene scene = Ring(3, 1.0);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.05, &cameras, &points);
  BilinearOptions options;
  options.max_iterations = 60;
  options.function_tolerance = 0;
  options.record_half_steps = true;
  const BilinearSummary s = RunBilinear(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable());
  EXPECT_GT(s.conditionings, 0);
  for (int k = 1; k <= s.iterations; ++k) {
    const double tol = 1e-12 * s.start_costs[k - 1];
    ASSERT_LE(s.camera_step_costs[k - 1], s.start_costs[k - 1] + tol) << k;
    ASSERT_LE(s.history[k].cost, s.camera_step_costs[k - 1] + tol) << k;
  }
}

TEST(Bilinear, RecoversNoiseFreeMissingData) {
  const SyntheticScene scene = Ring(5, 0.0);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.01, &cameras, &points);
  BilinearOptions options;
  options.max_iterations = 3000;
  options.function_tolerance = 0;
  options.record_reprojection_errors = false;
  options.callback = [](const IterationRecord& r) {
    return r.cost < 1e-26 ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  const BilinearSummary s = RunBilinear(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).max_px, 1e-8) << s.BriefReport();
  EXPECT_TRUE(s.warnings.empty());
}

TEST(Bilinear, SameResultForAnyThreadCount) {
  const SyntheticScene scene = Ring(7, 0.5, 30, 500);
  Cameras c0;
  Points4 p0;
  PerturbedTruth(scene, 0.05, &c0, &p0);
  BilinearOptions options;
  options.max_iterations = 25;
  Cameras c1 = c0, c2 = c0;
  Points4 p1 = p0, p2 = p0;
  const BilinearSummary a = RunBilinear(options, scene.tracks, &c1, &p1);
  options.num_threads = 2;
  const BilinearSummary b = RunBilinear(options, scene.tracks, &c2, &p2);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) EXPECT_EQ(a.history[k].cost, b.history[k].cost);
  for (std::size_t i = 0; i < c1.size(); ++i) EXPECT_EQ(c1[i], c2[i]);
  EXPECT_EQ(p1, p2);
}

// The AVX2 kernels and the portable ones compute the same sums in other
// orders: the iterations agree to rounding. Skipped where the CPU or the build
// lacks AVX2 (both runs would use the portable kernels and prove nothing).
TEST(Bilinear, VectorizedKernelsAgreeWithPortableOnes) {
  if (bilinear_kernels::Avx2Kernels() == nullptr) GTEST_SKIP() << "no AVX2 + FMA kernels here";
  const SyntheticScene scene = Ring(8, 0.5, 30, 500);
  Cameras c0;
  Points4 p0;
  PerturbedTruth(scene, 0.05, &c0, &p0);
  BilinearOptions options;
  options.max_iterations = 25;
  Cameras c1 = c0, c2 = c0;
  Points4 p1 = p0, p2 = p0;
  const BilinearSummary a = RunBilinear(options, scene.tracks, &c1, &p1);
  setenv("PSFM_SIMD", "portable", 1);
  const BilinearSummary b = RunBilinear(options, scene.tracks, &c2, &p2);
  unsetenv("PSFM_SIMD");
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) {
    EXPECT_NEAR(a.history[k].cost, b.history[k].cost, 1e-9 * b.history[k].cost) << k;
  }
  EXPECT_NEAR(a.history.back().normalized_cost_px, b.history.back().normalized_cost_px,
              1e-9 * b.history.back().normalized_cost_px);
  EXPECT_EQ(a.extrapolations_accepted, b.extrapolations_accepted);
}

// The normalized cost every record carries comes from the pass that computes
// E; it must be ReprojectionStats' figure.
TEST(Bilinear, RecordedNormalizedCostIsTheReprojectionStatsOne) {
  const SyntheticScene scene = Ring(9, 1.0, 20, 300);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.02, &cameras, &points);
  BilinearOptions options;
  options.max_iterations = 10;
  options.record_reprojection_errors = false;
  std::vector<double> recorded, measured;
  options.observer = [&](const IterationRecord& r, const Cameras& c, const Points4& p) {
    recorded.push_back(r.normalized_cost_px);
    measured.push_back(ReprojectionStats(scene.tracks, c, p).normalized_cost_px);
  };
  RunBilinear(options, scene.tracks, &cameras, &points);
  ASSERT_EQ(recorded.size(), measured.size());
  for (std::size_t k = 0; k < recorded.size(); ++k) EXPECT_NEAR(recorded[k], measured[k], 1e-9 * measured[k]);
}

TEST(Bilinear, FillsMissingCamerasAndPointsFromTheOthers) {
  const SyntheticScene scene = Ring(9, 0.0);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.0, &cameras, &points);
  cameras[4].setConstant(std::nan(""));
  points.col(17).setConstant(std::nan(""));
  points.col(18).setZero();
  BilinearOptions options;
  options.max_iterations = 0;
  const BilinearSummary s = RunBilinear(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.cameras_filled, 1);
  EXPECT_EQ(s.points_filled, 2);
  EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).max_px, 1e-6);
}

TEST(Bilinear, NoCollapseOverLongRunsOnMissingData) {
  // Scene (c), 20 seeds, 1000 iterations each with the default conditioning:
  // no trivial_solution warning, and the error stays at the noise level.
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const SyntheticScene scene = Ring(100 + seed, 1.0, 20, 200);
    Cameras cameras;
    Points4 points;
    PerturbedTruth(scene, 0.05, &cameras, &points);
    BilinearOptions options;
    options.max_iterations = 1000;
    options.function_tolerance = 0;
    options.record_reprojection_errors = false;
    const BilinearSummary s = RunBilinear(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    EXPECT_TRUE(s.warnings.empty()) << seed << ": " << s.warnings[0].message;
    EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).normalized_cost_px, 1.5) << seed;
  }
}

TEST(Bilinear, FailsClearlyWhenAFrameCannotBeEstimated) {
  const SyntheticScene scene = Ring(11, 0.0);
  Cameras cameras;
  Points4 points;
  PerturbedTruth(scene, 0.0, &cameras, &points);
  cameras[2].setConstant(std::nan(""));
  points.setConstant(std::nan(""));
  const BilinearSummary s = RunBilinear({}, scene.tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("frame 2"));
  BilinearOptions bad;
  bad.num_threads = 0;
  EXPECT_THROW(RunBilinear(bad, scene.tracks, &cameras, &points), UsageError);
}

}  // namespace
}  // namespace psfm
