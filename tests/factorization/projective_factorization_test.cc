#include "psfm/factorization/projective_factorization.h"

#include "psfm/eval/reprojection.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

SyntheticScene NoiseFree(std::uint64_t seed) {
  MahamudSceneOptions options;
  options.noise_px = 0.0;
  return MakeMahamudScene(options, seed);
}

using Runner = ProjectiveFactorizationSummary (*)(const ProjectiveFactorizationOptions&,
                                                  const Tracks&, Cameras*, Points4*);

TEST(ConvergentFactorization, ErrorNeverIncreasesOverManyNoisyScenes) {
  ProjectiveFactorizationOptions options;
  options.max_iterations = 60;
  options.function_tolerance = 0;
  options.record_reprojection_errors = false;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    MahamudSceneOptions scene_options;
    scene_options.noise_px = 1.0 + (seed % 3);
    const SyntheticScene scene = MakeMahamudScene(scene_options, seed);
    Cameras cameras;
    Points4 points;
    const ProjectiveFactorizationSummary s =
        RunConvergentFactorization(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    ASSERT_EQ(s.rank_step_costs.size(), s.history.size() - 1);
    // E after the rank step of iteration k >= E after its depth step >= E
    // after the next rank step, to rounding.
    for (std::size_t k = 1; k < s.history.size(); ++k) {
      const double tol = 1e-12 * s.history[k - 1].cost;  // relative to the value compared
      ASSERT_LE(s.history[k].cost, s.rank_step_costs[k - 1] + tol) << "seed " << seed << " k " << k;
      if (k < s.rank_step_costs.size()) {
        ASSERT_LE(s.rank_step_costs[k], s.history[k].cost + tol) << "seed " << seed << " k " << k;
      }
      ASSERT_LE(s.history[k].cost, s.history[k - 1].cost + tol) << "seed " << seed << " k " << k;
    }
  }
}

class NoiseFreeRecovery : public ::testing::TestWithParam<int> {};

TEST_P(NoiseFreeRecovery, ReachesZeroError) {
  const bool sturm_triggs = GetParam() == 1;
  const Runner run = sturm_triggs ? RunSturmTriggs : RunConvergentFactorization;
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    const SyntheticScene scene = NoiseFree(seed);
    ProjectiveFactorizationOptions options;
    options.max_iterations = 20000;
    options.function_tolerance = 0;
    options.record_reprojection_errors = false;
    // Stop once the data is explained: the error keeps falling geometrically.
    options.callback = [](const IterationRecord& r) {
      return r.cost < 1e-26 ? CallbackReturn::kStop : CallbackReturn::kContinue;
    };
    Cameras cameras;
    Points4 points;
    const ProjectiveFactorizationSummary s = run(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
    const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
    EXPECT_LT(stats.max_px, 1e-9) << s.BriefReport();
    EXPECT_TRUE(s.warnings.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, NoiseFreeRecovery, ::testing::Values(0, 1),
                         [](const auto& info) {
                           return std::string(info.param == 1 ? "SturmTriggs" : "Convergent");
                         });

TEST(ProjectiveFactorization, SubspaceIterationMatchesFullSvd) {
  const SyntheticScene scene = MakeMahamudScene({}, 5);
  for (Runner run : {RunSturmTriggs, RunConvergentFactorization}) {
    ProjectiveFactorizationOptions options;
    options.max_iterations = 30;
    options.function_tolerance = 0;
    Cameras c1, c2;
    Points4 p1, p2;
    const auto a = run(options, scene.tracks, &c1, &p1);
    options.rank_solver = RankSolver::kFullSvd;
    const auto b = run(options, scene.tracks, &c2, &p2);
    ASSERT_EQ(a.history.size(), b.history.size());
    for (std::size_t k = 0; k < a.history.size(); ++k) {
      EXPECT_NEAR(a.history[k].cost, b.history[k].cost, 1e-11 * b.history[0].cost) << k;
      EXPECT_NEAR(a.history[k].mean_error_px, b.history[k].mean_error_px, 1e-8) << k;
    }
    EXPECT_EQ(a.rank_fallbacks, 0);
  }
}

TEST(ProjectiveFactorization, NoisySceneReachesThePapersErrors) {
  // Mahamud §5.1 / Fig. 1: about 1 px mean training error with 1 px noise.
  const SyntheticScene scene = MakeMahamudScene({}, 21);
  for (Runner run : {RunSturmTriggs, RunConvergentFactorization}) {
    Cameras cameras;
    Points4 points;
    const auto s = run({}, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable());
    // Sturm–Triggs meets the tolerance (56 iterations measured). F does not:
    // its E keeps falling slowly for ever as it drifts toward a trivial zero
    // (measured: E 0.0235 -> 1.2e-10 in 1e5 iterations, frame 2's depths -> 0,
    // mean error 1.17 -> 1.51 px), so it stops at the cap, with errors still
    // those of the optimum after the default 1000 iterations.
    if (run == RunSturmTriggs) EXPECT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
    const ErrorStats stats = ReprojectionStats(scene.tracks, cameras, points);
    EXPECT_LT(stats.mean_px, 1.6) << s.BriefReport();
    EXPECT_LT(stats.mean_px, s.history[0].mean_error_px);
  }
}

TEST(ProjectiveFactorization, EpipolarStartConverges) {
  const SyntheticScene scene = MakeMahamudScene({}, 4);
  ProjectiveFactorizationOptions options;
  options.initial_depths = InitialDepths::kEpipolar;
  for (Runner run : {RunSturmTriggs, RunConvergentFactorization}) {
    Cameras cameras;
    Points4 points;
    const auto s = run(options, scene.tracks, &cameras, &points);
    ASSERT_TRUE(s.IsSolutionUsable());
    EXPECT_TRUE(s.warnings.empty()) << s.warnings[0].message;
    EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).mean_px, 1.6);
  }
}

TEST(ProjectiveFactorization, MissingDataPointsToBilinear) {
  RingSceneOptions ring;
  ring.num_frames = 10;
  ring.num_tracks = 200;
  ring.visible_fraction = 0.5;
  const SyntheticScene scene = MakeRingScene(ring, 1);
  for (Runner run : {RunSturmTriggs, RunConvergentFactorization}) {
    Cameras cameras;
    Points4 points;
    const auto s = run({}, scene.tracks, &cameras, &points);
    EXPECT_FALSE(s.IsSolutionUsable());
    EXPECT_THAT(s.message, HasSubstr("--method bilinear"));
  }
}

TEST(ProjectiveFactorization, ReportsACollapsedStart) {
  // Depths zero in every frame but the first: the scaled data matrix has rank
  // 3, E = 0 from the start and the Sturm–Triggs update keeps the other rows
  // at zero — a trivial zero of E (Mahamud §2), which must be reported.
  const SyntheticScene scene = MakeMahamudScene({}, 8);
  ProjectiveFactorizationOptions options;
  options.initial_depths = InitialDepths::kGiven;
  options.given_depths = MatX::Zero(scene.tracks.num_frames(), scene.tracks.num_tracks());
  options.given_depths.row(0).setOnes();
  options.max_iterations = 5;
  Cameras cameras;
  Points4 points;
  const auto s = RunSturmTriggs(options, scene.tracks, &cameras, &points);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_EQ(s.warnings[0].code, "trivial_solution");
  EXPECT_THAT(s.warnings[0].message, HasSubstr("iteration 0"));
  EXPECT_THAT(s.message, HasSubstr("trivial solution"));
  EXPECT_LT(s.final_cost, 1e-20);  // E is zero there: a small E alone proves nothing
}

TEST(ProjectiveFactorization, CallbackStopsAndOptionsAreChecked) {
  const SyntheticScene scene = MakeMahamudScene({}, 2);
  ProjectiveFactorizationOptions options;
  options.callback = [](const IterationRecord& r) {
    return r.iteration == 3 ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  Cameras cameras;
  Points4 points;
  const auto s = RunConvergentFactorization(options, scene.tracks, &cameras, &points);
  EXPECT_EQ(s.termination, Termination::kUserStopped);
  EXPECT_EQ(s.iterations, 3);
  EXPECT_EQ(s.history.size(), 4u);
  options.max_iterations = -1;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THROW(RunSturmTriggs(options, scene.tracks, &cameras, &points), UsageError);
}

}  // namespace
}  // namespace psfm
