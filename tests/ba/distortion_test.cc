// Bundle adjustment with radial distortion (issue "Real lenses"): the
// distorted residual's analytic Jacobians against central differences, in
// every camera parameterization; k1, k2 recovered from scenes seen through
// known lenses, per frame and shared, in every gauge; a held lens left as it
// is; bad lenses refused.
#include <cmath>
#include <memory>
#include <random>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/ba/reprojection_cost.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

double Gaussian() {
  static std::normal_distribution<double> n(0.0, 1.0);
  return n(testing::Rng());
}

// The residual at (camera block, P, k), and its three Jacobians (row-major).
struct Evaluation {
  bool ok = false;
  Vec2 r;
  Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor> J[3];
};

Evaluation Evaluate(const ceres::CostFunction& cost, const std::vector<Eigen::VectorXd>& blocks) {
  Evaluation e;
  std::vector<const double*> parameters;
  std::vector<double*> jacobians;
  for (int b = 0; b < 3; ++b) {
    parameters.push_back(blocks[b].data());
    e.J[b].resize(2, blocks[b].size());
    jacobians.push_back(e.J[b].data());
  }
  e.ok = cost.Evaluate(parameters.data(), e.r.data(), jacobians.data());
  return e;
}

// Every Jacobian of `cost` at `blocks` against central differences.
void ExpectJacobiansMatchCentralDifferences(const ceres::CostFunction& cost,
                                            const std::vector<Eigen::VectorXd>& blocks,
                                            const std::string& what) {
  const Evaluation at = Evaluate(cost, blocks);
  ASSERT_TRUE(at.ok) << what;
  const char* names[3] = {"camera", "point", "k"};
  for (int b = 0; b < 3; ++b) {
    for (Eigen::Index c = 0; c < blocks[b].size(); ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(blocks[b](c)));
      std::vector<Eigen::VectorXd> plus = blocks, minus = blocks;
      plus[b](c) += h;
      minus[b](c) -= h;
      const Vec2 numeric = (Evaluate(cost, plus).r - Evaluate(cost, minus).r) / (2 * h);
      const double scale = std::max(1.0, at.J[b].col(c).norm());
      EXPECT_LT((numeric - at.J[b].col(c)).norm(), 1e-6 * scale)
          << what << ": " << names[b] << " column " << c << ", analytic "
          << at.J[b].col(c).transpose() << ", numeric " << numeric.transpose();
    }
  }
}

TEST(DistortedReprojectionError, JacobiansMatchCentralDifferencesInEveryParameterization) {
  for (int trial = 0; trial < 5; ++trial) {
    // A camera and a point in front of it, in normalized coordinates (the
    // projection within about 1 of the origin), and a lens about a centre off
    // the origin with k1 from −0.3 to 0.1.
    Vec12 m;
    for (int k = 0; k < 12; ++k) m(k) = 0.3 * Gaussian();
    m.segment<4>(8) << 0.0, 0.0, 1.0, 3.0;
    Vec4 P(Gaussian(), Gaussian(), Gaussian(), 1.0);
    P.normalize();
    const Vec2 centre(0.1 * Gaussian(), 0.1 * Gaussian());
    const double unit = 0.8, scale = 0.004;
    const double x = 0.2 * Gaussian(), y = 0.2 * Gaussian();
    Eigen::VectorXd k(2);
    k << -0.3 + 0.1 * trial, 0.05 * Gaussian();

    DistortedReprojectionError<12> full(x, y, scale, centre, unit, nullptr);
    ExpectJacobiansMatchCentralDifferences(full, {m, P, k}, "12 entries");

    AffineCameraChart view, two_view;
    ASSERT_TRUE(MakeViewChart(m, &view));
    ASSERT_TRUE(MakeTwoViewChart(m, &two_view));
    const Eigen::VectorXd delta11 = 0.01 * Eigen::VectorXd::Random(11);
    const Eigen::VectorXd delta7 = 0.01 * Eigen::VectorXd::Random(7);
    DistortedReprojectionError<11> charted11(x, y, scale, centre, unit, &view);
    ExpectJacobiansMatchCentralDifferences(charted11, {delta11, P, k}, "further view's chart");
    DistortedReprojectionError<7> charted7(x, y, scale, centre, unit, &two_view);
    ExpectJacobiansMatchCentralDifferences(charted7, {delta7, P, k}, "two-view chart");

    // Without distortion it is the pinhole residual.
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(2);
    const Evaluation distorted = Evaluate(full, {m, P, zero});
    ProjectiveReprojectionError pinhole(x, y, scale);
    const double* parameters[2] = {m.data(), P.data()};
    Vec2 r;
    ASSERT_TRUE(pinhole.Evaluate(parameters, r.data(), nullptr));
    EXPECT_LT((distorted.r - r).norm(), 1e-12 * std::max(1.0, r.norm()));
  }
}

// A ring of frames seen through lenses, with missing data; the points, close
// to the cameras, fill most of the image (ρ up to about 0.7).
SyntheticScene LensRing(const std::vector<double>& k1, double k2, std::uint64_t seed) {
  RingSceneOptions ring;
  ring.num_frames = static_cast<int>(k1.size());
  ring.num_tracks = 600;
  ring.visible_fraction = 0.35;
  ring.ring_radius = 2.2;
  ring.focal_px = 900;
  ring.noise_px = 0.5;
  SyntheticScene scene = MakeRingScene(ring, seed);
  std::vector<RadialDistortion> lenses;
  for (double k : k1) lenses.push_back(ImageLens(ring.image_size, ring.image_size, k, k2));
  return WithLenses(std::move(scene), lenses, seed);
}

// The truth's cameras and points, moved by `relative` in each frame's
// normalized coordinates, and lenses without distortion about the same
// centres: the start bundle adjustment must find the lenses from.
void PinholeStart(const SyntheticScene& scene, double relative, Cameras* cameras, Points4* points,
                  std::vector<RadialDistortion>* lenses) {
  const HartleyNormalization n = HartleyNormalization::Compute(scene.tracks);
  cameras->resize(scene.cameras.size());
  for (FrameIndex f = 0; f < scene.tracks.num_frames(); ++f) {
    Mat34 M = NormalizedCamera(n.NormalizeCamera(f, scene.cameras[f]));
    for (int k = 0; k < 12; ++k) M.data()[k] += relative * Gaussian();
    (*cameras)[f] = n.DenormalizeCamera(f, M);
  }
  *points = HomogeneousPoints(scene.points);
  lenses->clear();
  for (const FrameInfo& info : scene.tracks.frame_infos()) {
    RadialDistortion lens = *info.lens;
    lens.k1 = lens.k2 = 0.0;
    lenses->push_back(lens);
  }
}

// The cost of the truth seen through the true lenses: the noise level.
double TruthCost(const SyntheticScene& scene) {
  std::vector<RadialDistortion> lenses;
  for (const FrameInfo& info : scene.tracks.frame_infos()) lenses.push_back(*info.lens);
  return ReprojectionStats(scene.tracks, scene.cameras, HomogeneousPoints(scene.points), lenses)
      .normalized_cost_px;
}

TEST(BundleAdjustmentWithLenses, RecoversEachFramesDistortionInEveryGauge) {
  std::vector<double> k1;
  for (int f = 0; f < 24; ++f) k1.push_back(-0.3 + 0.4 * f / 23.0);  // −0.3 … 0.1
  const SyntheticScene scene = LensRing(k1, 0.02, 21);
  const double truth = TruthCost(scene);
  for (Gauge gauge : {Gauge::kOrtho, Gauge::kFree, Gauge::kParfree}) {
    Cameras cameras;
    Points4 points;
    std::vector<RadialDistortion> lenses;
    PinholeStart(scene, 1e-3, &cameras, &points, &lenses);
    BundleAdjustmentOptions options;
    options.gauge = gauge;
    options.distortion = DistortionModel::kPerFrame;
    const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points, &lenses);
    ASSERT_TRUE(s.IsSolutionUsable()) << ToString(gauge) << ": " << s.message;
    EXPECT_GT(s.initial_normalized_cost_px, 5 * truth) << "the lenses matter";
    // The maximum-likelihood fit lies at or below the truth's cost (measured:
    // 0.4409 against 0.4966 px, the ratio √(1 − parameters / residuals)).
    EXPECT_LT(s.final_normalized_cost_px, truth * 1.001) << ToString(gauge);
    double worst = 0;
    for (FrameIndex f = 0; f < 24; ++f) worst = std::max(worst, std::abs(lenses[f].k1 - k1[f]));
    // 0.5 px noise on about 200 points a frame spanning ρ up to 0.7: k1
    // within 0.02 of the truth (measured: 0.015 at the worst of 24 frames).
    EXPECT_LT(worst, 0.02) << ToString(gauge);
    const int cameras_parameters = gauge == Gauge::kOrtho ? 7 + 11 * 22
                                   : gauge == Gauge::kFree ? 12 * 24
                                                           : 12 * 23;
    EXPECT_EQ(s.num_parameters, cameras_parameters + 3 * s.num_adjusted_tracks + 2 * 24)
        << "two lens parameters a frame";
  }
}

TEST(BundleAdjustmentWithLenses, RecoversOneSharedLensAndHoldsAGivenOne) {
  const SyntheticScene scene = LensRing(std::vector<double>(20, -0.2), 0.03, 22);
  const double truth = TruthCost(scene);
  Cameras cameras;
  Points4 points;
  std::vector<RadialDistortion> lenses;
  PinholeStart(scene, 1e-3, &cameras, &points, &lenses);

  // Held at zero: the pinhole optimum, far above the noise.
  BundleAdjustmentOptions options;
  Cameras held_cameras = cameras;
  Points4 held_points = points;
  std::vector<RadialDistortion> held = lenses;
  const BundleAdjustmentSummary h = RunBundleAdjustment(options, scene.tracks, &held_cameras, &held_points, &held);
  ASSERT_TRUE(h.IsSolutionUsable()) << h.message;
  EXPECT_GT(h.final_normalized_cost_px, 1.5 * truth);  // measured: 0.952 against 0.503 px
  for (const RadialDistortion& lens : held) EXPECT_EQ(lens.k1, 0.0);

  options.distortion = DistortionModel::kShared;
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points, &lenses);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_LT(s.final_normalized_cost_px, truth * 1.001);
  EXPECT_EQ(s.num_parameters, 7 + 11 * 18 + 3 * s.num_adjusted_tracks + 2);
  for (const RadialDistortion& lens : lenses) {
    EXPECT_EQ(lens.k1, lenses[0].k1);
    EXPECT_EQ(lens.k2, lenses[0].k2);
  }
  EXPECT_NEAR(lenses[0].k1, -0.2, 0.005);
  EXPECT_NEAR(lenses[0].k2, 0.03, 0.02);
  // The summary's statistics are in observed pixels, with the lens.
  EXPECT_NEAR(s.final_normalized_cost_px,
              ReprojectionStats(scene.tracks, cameras, points, lenses).normalized_cost_px, 1e-9);
}

TEST(BundleAdjustmentWithLenses, PsfmsOwnLoopReachesCeresOptimum) {
  // psfm's Levenberg–Marquardt (iterative Schur, the gauge coarse space, the
  // segmented one too) with the lens in each camera's block, against Ceres'
  // dense Schur: one optimum, the same lenses.
  std::vector<double> k1;
  for (int f = 0; f < 24; ++f) k1.push_back(-0.25 + 0.2 * f / 23.0);
  const SyntheticScene scene = LensRing(k1, 0.0, 24);
  Cameras start_cameras;
  Points4 start_points;
  std::vector<RadialDistortion> start_lenses;
  PinholeStart(scene, 1e-3, &start_cameras, &start_points, &start_lenses);
  BundleAdjustmentOptions dense;
  dense.distortion = DistortionModel::kPerFrame;
  dense.linear_solver = BundleLinearSolver::kDenseSchur;
  dense.function_tolerance = 1e-14;
  dense.max_iterations = 100;
  Cameras cameras = start_cameras;
  Points4 points = start_points;
  std::vector<RadialDistortion> lenses = start_lenses;
  const BundleAdjustmentSummary reference =
      RunBundleAdjustment(dense, scene.tracks, &cameras, &points, &lenses);
  ASSERT_TRUE(reference.IsSolutionUsable()) << reference.message;
  for (int segment_frames : {0, 8}) {
    for (Gauge gauge : {Gauge::kOrtho, Gauge::kFree}) {
      BundleAdjustmentOptions own = dense;
      own.gauge = gauge;
      own.linear_solver = BundleLinearSolver::kIterativeSchur;
      own.iterative_preconditioner = IterativePreconditioner::kGaugeCoarse;
      own.coarse_segment_frames = segment_frames;
      own.embedded_point_iterations = 2;
      Cameras c = start_cameras;
      Points4 p = start_points;
      std::vector<RadialDistortion> l = start_lenses;
      const BundleAdjustmentSummary s = RunBundleAdjustment(own, scene.tracks, &c, &p, &l);
      ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
      EXPECT_EQ(s.preconditioner_used, "gauge_coarse") << "psfm's own loop ran";
      EXPECT_NEAR(s.final_normalized_cost_px, reference.final_normalized_cost_px,
                  1e-6 * reference.final_normalized_cost_px)
          << ToString(gauge) << ", segments of " << segment_frames;
      EXPECT_EQ(s.num_parameters, reference.num_parameters + (gauge == Gauge::kFree ? 12 * 24 - (7 + 11 * 22) : 0));
      for (FrameIndex f = 0; f < 24; ++f) {
        EXPECT_NEAR(l[f].k1, lenses[f].k1, 1e-4) << "frame " << f;
      }
    }
  }
}

TEST(BundleAdjustmentWithLenses, RefusesALensThatIsNotFinite) {
  const SyntheticScene scene = LensRing(std::vector<double>(10, -0.1), 0.0, 23);
  Cameras cameras;
  Points4 points;
  std::vector<RadialDistortion> lenses;
  PinholeStart(scene, 0.0, &cameras, &points, &lenses);
  lenses[3].k1 = std::nan("");
  BundleAdjustmentOptions options;
  options.distortion = DistortionModel::kPerFrame;
  const BundleAdjustmentSummary s = RunBundleAdjustment(options, scene.tracks, &cameras, &points, &lenses);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, ::testing::HasSubstr("lens of frame 3"));
  lenses.pop_back();
  EXPECT_THROW(RunBundleAdjustment(options, scene.tracks, &cameras, &points, &lenses), UsageError);
}

TEST(BundleAdjustmentWithLenses, NamesRoundTrip) {
  for (DistortionModel m : {DistortionModel::kNone, DistortionModel::kShared, DistortionModel::kPerFrame}) {
    DistortionModel parsed = DistortionModel::kNone;
    ASSERT_TRUE(ParseDistortionModel(ToString(m), &parsed));
    EXPECT_EQ(parsed, m);
  }
  DistortionModel untouched = DistortionModel::kShared;
  EXPECT_FALSE(ParseDistortionModel("perframe", &untouched));
  EXPECT_EQ(untouched, DistortionModel::kShared);
}

}  // namespace
}  // namespace psfm
