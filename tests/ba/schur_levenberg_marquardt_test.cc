// psfm's own Levenberg–Marquardt (src/ba/schur_levenberg_marquardt.h): the
// O(observations) formula for Zᵀ S Z equals Zᵀ (S Z) from the explicit reduced
// camera system for every kind of camera (constant, 12 free, one entry held,
// ORTHO's two-view chart) with and without a robust loss and norm residuals;
// the gauge directions are null directions of the undamped S when every
// camera is free; and on a ring with a fixed gauge the coarse space cuts the
// CG iterations to about FREE's without changing where LM goes.
#include "ba/schur_levenberg_marquardt.h"

#include <iostream>
#include <random>

#include "psfm/ba/affine_camera_chart.h"
#include "psfm/ba/ortho_manifolds.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm::ba_internal {
namespace {

// A ring scene's truth, disturbed, in normalized coordinates (as
// RunBundleAdjustment hands it over), optionally in the ORTHO frame of frames
// 0 and 1.
struct Fixture {
  CameraBlocks m;
  Points4 P;
  std::vector<ReprojectionTerm> terms;
  std::vector<double> scale;

  Fixture(int frames, int tracks, bool ortho_frame) {
    RingSceneOptions ring;
    ring.num_frames = frames;
    ring.num_tracks = tracks;
    ring.visible_fraction = 0.3;
    ring.noise_px = 0.5;
    const SyntheticScene scene = MakeRingScene(ring, 3);
    const HartleyNormalization n = HartleyNormalization::Compute(scene.tracks);
    Cameras cameras(frames);
    std::normal_distribution<double> g;
    for (FrameIndex f = 0; f < frames; ++f) {
      cameras[f] = NormalizedCamera(n.NormalizeCamera(f, scene.cameras[f]));
      for (int k = 0; k < 12; ++k) cameras[f].data()[k] += 0.01 * g(testing::Rng());
    }
    Points4 points = HomogeneousPoints(scene.points);
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      for (int k = 0; k < 3; ++k) points(k, j) += 0.01 * g(testing::Rng());
    }
    if (ortho_frame) {
      std::string why;
      EXPECT_TRUE(BringToOrthoGauge(0, 1, &cameras, &points, &why)) << why;
    }
    for (const Mat34& M : cameras) {
      Vec12 rows;
      for (int r = 0; r < 3; ++r) rows.segment<4>(4 * r) = M.row(r).transpose();
      m.push_back(rows);
    }
    P = points.colwise().normalized();
    for (const Observation& o : scene.tracks.observations()) {
      const Vec2 x = n.NormalizePoint(o.frame, Vec2(o.x, o.y));
      terms.push_back({o.frame, o.track, x.x(), x.y()});
    }
    for (FrameIndex f = 0; f < frames; ++f) scale.push_back(n.transform(f)(0, 0));
  }

  SchurLmProblem Problem() {
    SchurLmProblem p;
    p.cameras = &m;
    p.points = &P;
    p.terms = &terms;
    p.scale = &scale;
    p.free_entries.assign(m.size(), std::vector<int>());
    return p;
  }
};

std::vector<int> AllEntries() {
  std::vector<int> all(12);
  for (int e = 0; e < 12; ++e) all[e] = e;
  return all;
}

// ORTHO's pattern: camera 0 constant, camera 1 on its two-view chart (7
// free), the others with their largest entry held (11 free).
void OrthoPattern(const CameraBlocks& m, SchurLmProblem* p) {
  for (std::size_t f = 1; f < m.size(); ++f) {
    AffineCameraChart chart;
    ASSERT_TRUE(f == 1 ? MakeTwoViewChart(m[f], &chart) : MakeViewChart(m[f], &chart));
    p->free_entries[f].assign(chart.free.begin(), chart.free.begin() + chart.tangent_size);
  }
}

void ExpectCoarseFormulaExact(const SchurLmProblem& p, double lambda) {
  const ReducedCameraSystemForTest s = BuildReducedCameraSystemForTest(p, lambda);
  const Eigen::MatrixXd direct = s.Z.transpose() * s.S * s.Z;
  const double size = direct.cwiseAbs().maxCoeff();
  ASSERT_GT(size, 0.0);
  EXPECT_LT((s.coarse - direct).cwiseAbs().maxCoeff(), 1e-9 * size)
      << "formula\n" << s.coarse.topLeftCorner(4, 4) << "\ndirect\n" << direct.topLeftCorner(4, 4);
  EXPECT_LT((s.S - s.S.transpose()).cwiseAbs().maxCoeff(), 1e-9 * s.S.cwiseAbs().maxCoeff());
}

TEST(SchurLevenbergMarquardt, CoarseMatrixFormulaMatchesTheReducedSystem) {
  Fixture fixture(12, 120, true);
  SchurLmProblem ortho = fixture.Problem();
  OrthoPattern(fixture.m, &ortho);
  for (double lambda : {1e-4, 1e-1}) ExpectCoarseFormulaExact(ortho, lambda);

  SchurLmProblem parfree = fixture.Problem();
  for (std::size_t f = 1; f < fixture.m.size(); ++f) parfree.free_entries[f] = AllEntries();
  ExpectCoarseFormulaExact(parfree, 1e-3);

  // A robust loss reweights every term, the norm residuals add to U.
  SchurLmProblem robust = ortho;
  robust.loss = RobustLoss::kCauchy;
  robust.loss_scale = 0.3;
  robust.norm_weight.assign(fixture.m.size(), 0.7);
  ExpectCoarseFormulaExact(robust, 1e-3);
}

TEST(SchurLevenbergMarquardt, SegmentedCoarseMatrixFormulaMatchesTheReducedSystem) {
  // The gauge directions once per segment of consecutive frames (long
  // sequences): segments 0-3, 4-7, 8-11 of a ring whose views overlap, so
  // that points couple neighbouring segments, and the last with the first.
  Fixture fixture(12, 120, true);
  SchurLmProblem ortho = fixture.Problem();
  OrthoPattern(fixture.m, &ortho);
  for (FrameIndex f = 0; f < 12; ++f) ortho.coarse_segment.push_back(f / 4);
  for (double lambda : {1e-4, 1e-1}) ExpectCoarseFormulaExact(ortho, lambda);
  const ReducedCameraSystemForTest s = BuildReducedCameraSystemForTest(ortho, 1e-3);
  EXPECT_EQ(s.Z.cols(), 48);
  const double closing = s.coarse.block(0, 32, 16, 16).cwiseAbs().maxCoeff();
  EXPECT_GT(closing, 0.0);  // the loop closes

  SchurLmProblem robust = ortho;
  robust.loss = RobustLoss::kCauchy;
  robust.loss_scale = 0.3;
  robust.norm_weight.assign(fixture.m.size(), 0.7);
  ExpectCoarseFormulaExact(robust, 1e-3);
}

TEST(SchurLevenbergMarquardt, GaugeDirectionsAreNullWhenEveryCameraIsFree) {
  Fixture fixture(10, 100, false);
  SchurLmProblem free = fixture.Problem();
  for (auto& entries : free.free_entries) entries = AllEntries();
  const ReducedCameraSystemForTest s = BuildReducedCameraSystemForTest(free, 0.0);
  const Eigen::MatrixXd SZ = s.S * s.Z;
  // Relative to what S does to a generic vector of the same size.
  const Eigen::MatrixXd SR = s.S * Eigen::MatrixXd::Random(s.S.rows(), 16) * (s.Z.norm() / 4.0);
  EXPECT_LT(SZ.norm(), 1e-9 * SR.norm());
  // The undamped right-hand side has no component along them either.
  EXPECT_LT((s.Z.transpose() * s.rhs).norm(), 1e-9 * s.Z.norm() * s.rhs.norm());
}

TEST(SchurLevenbergMarquardt, CoarseSpaceCutsConjugateGradientIterationsForAFixedGauge) {
  const Fixture start(48, 500, true);
  struct Run {
    int cg = 0;
    double cost = 0;
  };
  auto run = [&](bool ortho, bool coarse) {
    Fixture f = start;
    SchurLmProblem p = f.Problem();
    if (ortho) {
      OrthoPattern(f.m, &p);
    } else {
      for (auto& entries : p.free_entries) entries = AllEntries();
    }
    SchurLmOptions options;
    options.max_iterations = 5;
    options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 0;
    options.initial_trust_region_radius = ortho ? 1e6 : 1e4;
    options.coarse_space = coarse;
    const SchurLmSummary s = SolveSchurLevenbergMarquardt(options, &p);
    EXPECT_EQ(s.termination, Termination::kMaxIterations) << s.message;
    EXPECT_EQ(s.used_coarse_space, ortho && coarse);
    return Run{s.linear_solver_iterations, s.final_cost};
  };
  const Run jacobi = run(true, false), coarse = run(true, true), free = run(false, true);
  std::cout << "CG iterations over 5 steps: ortho block Jacobi " << jacobi.cg << ", with the coarse space "
            << coarse.cg << ", free " << free.cg << "; costs " << jacobi.cost << ", " << coarse.cost
            << ", " << free.cost << "\n";
  EXPECT_LT(coarse.cg, jacobi.cg * 2 / 3);
  EXPECT_LE(coarse.cg, free.cg * 3 / 2);
  EXPECT_LE(coarse.cost, jacobi.cost * (1 + 1e-6));
}

// Refining the points after each step changes the path, not the optimum: the
// same cost at convergence, through decreasing costs, and a first step at
// least as good as the plain one (its points are then the best for its cameras).
TEST(SchurLevenbergMarquardt, EmbeddedPointIterationsReachTheSameOptimum) {
  const Fixture start(24, 300, true);
  auto run = [&](int point_iterations, int max_iterations, std::vector<double>* costs) {
    Fixture f = start;
    SchurLmProblem p = f.Problem();
    OrthoPattern(f.m, &p);
    SchurLmOptions options;
    options.eta = 1e-6;
    options.max_cg_iterations = 1000;
    options.max_iterations = max_iterations;
    options.point_iterations = point_iterations;
    options.callback = [&](int, double cost) {
      costs->push_back(cost);
      return true;
    };
    return SolveSchurLevenbergMarquardt(options, &p);
  };
  std::vector<double> plain_costs, embedded_costs, one_plain, one_embedded;
  const SchurLmSummary plain = run(0, 200, &plain_costs);
  const SchurLmSummary embedded = run(3, 200, &embedded_costs);
  std::cout << "iterations: plain " << plain.iterations << ", embedded " << embedded.iterations
            << "; costs " << plain.final_cost << ", " << embedded.final_cost << "\n";
  EXPECT_EQ(plain.termination, Termination::kConverged) << plain.message;
  EXPECT_EQ(embedded.termination, Termination::kConverged) << embedded.message;
  EXPECT_NEAR(embedded.final_cost, plain.final_cost, 1e-8 * plain.final_cost);
  for (std::size_t k = 1; k < embedded_costs.size(); ++k) {
    EXPECT_LE(embedded_costs[k], embedded_costs[k - 1]);
  }
  run(0, 1, &one_plain);
  run(3, 1, &one_embedded);
  ASSERT_EQ(one_plain.size(), 1u);
  ASSERT_EQ(one_embedded.size(), 1u);
  EXPECT_LT(one_embedded[0], one_plain[0]);
}

TEST(SchurLevenbergMarquardt, CallbackStopsAndKeepsTheBestIterate) {
  Fixture f(12, 120, true);
  SchurLmProblem p = f.Problem();
  OrthoPattern(f.m, &p);
  double start_cost = 0;
  ASSERT_TRUE(EvaluateCost(p, &start_cost));
  SchurLmOptions options;
  std::vector<double> costs;
  options.callback = [&](int iteration, double cost) {
    costs.push_back(cost);
    return iteration < 3;
  };
  const SchurLmSummary s = SolveSchurLevenbergMarquardt(options, &p);
  EXPECT_EQ(s.termination, Termination::kUserStopped);
  EXPECT_EQ(s.iterations, 3);
  ASSERT_EQ(costs.size(), 3u);
  double end_cost = 0;
  ASSERT_TRUE(EvaluateCost(p, &end_cost));
  EXPECT_DOUBLE_EQ(end_cost, costs.back());
  EXPECT_DOUBLE_EQ(s.final_cost, costs.back());
  EXPECT_LT(end_cost, start_cost);
  for (std::size_t k = 1; k < costs.size(); ++k) EXPECT_LE(costs[k], costs[k - 1]);
}

}  // namespace
}  // namespace psfm::ba_internal
