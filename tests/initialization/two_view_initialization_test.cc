#include "psfm/initialization/two_view_initialization.h"

#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

SyntheticScene Bartoli(int views, double noise, std::uint64_t seed) {
  BartoliSceneOptions options;
  options.num_views = views;
  options.noise_px = noise;
  return MakeBartoliScene(options, seed);
}

TEST(TwoViewInitialization, ExactOnNoiseFreeViews) {
  const SyntheticScene scene = Bartoli(5, 0.0, 3);
  Cameras cameras;
  Points4 points;
  const TwoViewInitializationSummary s = RunTwoViewInitialization({}, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.triangulated_tracks, scene.tracks.num_tracks());
  EXPECT_LT(ReprojectionStats(scene.tracks, cameras, points).max_px, 1e-6);
}

// The optimal triangulation minimizes the two-view reprojection error of each
// point given the cameras; the linear one does not.
TEST(TwoViewInitialization, OptimalTriangulationBeatsLinearOnTwoNoisyViews) {
  int better = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const SyntheticScene scene = Bartoli(2, 1.0, seed);
    Cameras c1, c2;
    Points4 p1, p2;
    TwoViewInitializationOptions options;
    ASSERT_TRUE(RunTwoViewInitialization(options, scene.tracks, &c1, &p1).IsSolutionUsable());
    options.optimal_triangulation = false;
    ASSERT_TRUE(RunTwoViewInitialization(options, scene.tracks, &c2, &p2).IsSolutionUsable());
    const double optimal = ReprojectionStats(scene.tracks, c1, p1).normalized_cost_px;
    const double linear = ReprojectionStats(scene.tracks, c2, p2).normalized_cost_px;
    EXPECT_LE(optimal, linear * (1 + 1e-9)) << seed;
    better += optimal < linear;
  }
  EXPECT_EQ(better, 10);
}

TEST(TwoViewInitialization, ChoosesTheRequestedPairOrTheMostShared) {
  const SyntheticScene scene = Bartoli(4, 0.5, 5);
  Cameras cameras;
  Points4 points;
  TwoViewInitializationOptions options;
  options.first_frame = 1;
  options.second_frame = 3;
  const TwoViewInitializationSummary s = RunTwoViewInitialization(options, scene.tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.first_frame, 1);
  EXPECT_EQ(s.second_frame, 3);
  EXPECT_TRUE(cameras[1].leftCols<3>().allFinite());
  options.second_frame = 1;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("differ"));
}

TEST(TwoViewInitialization, FailsClearlyOnTooFewSharedTracks) {
  BartoliSceneOptions o;
  o.num_points = 7;
  o.num_views = 2;
  const SyntheticScene scene = MakeBartoliScene(o, 1);
  Cameras cameras;
  Points4 points;
  const TwoViewInitializationSummary s = RunTwoViewInitialization({}, scene.tracks, &cameras, &points);
  EXPECT_FALSE(s.IsSolutionUsable());
  EXPECT_THAT(s.message, HasSubstr("8 correspondences"));
}

}  // namespace
}  // namespace psfm
