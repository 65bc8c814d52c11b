// The bilinear method on the shared real sets with missing data, from the
// default (incremental) initialization: no collapse over 1000 iterations, and
// within 1.5x of the best known optimum after 200 (Hong et al. 2016, Table 7:
// house 0.441660, corridor 0.272462, dinosaur trimmed 1.114493 px normalized
// cost). Skips when ../shared/data is absent.
#include "psfm/bilinear/bilinear.h"

#include <iostream>
#include <limits>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/track_io.h"
#include "support/test_support.h"

namespace psfm {
namespace {

struct RealSet {
  const char* path;
  double optimum;  // best known normalized cost, px (0 = none published)
  double after_200;  // measured, px
};

class BilinearRealData : public ::testing::TestWithParam<RealSet> {};

TEST_P(BilinearRealData, NoCollapseAndNearTheOptimum) {
  const RealSet set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.path);
  Result<Tracks> tracks = testing::ReadSharedTracks(set.path);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Cameras cameras;
  Points4 points;
  const IncrementalInitializationSummary init =
      RunIncrementalInitialization({}, *tracks, &cameras, &points);
  ASSERT_TRUE(init.IsSolutionUsable()) << init.message;
  BilinearOptions options;
  options.max_iterations = 1000;
  options.function_tolerance = 0;
  options.record_reprojection_errors = false;
  double at_200 = 0;
  options.observer = [&](const IterationRecord& r, const Cameras& c, const Points4& p) {
    if (r.iteration == 200) at_200 = ReprojectionStats(*tracks, c, p).normalized_cost_px;
  };
  const BilinearSummary s = RunBilinear(options, *tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0].message;
  EXPECT_EQ(s.collapse.collapsed(options.trivial), false);
  std::cout << set.path << ": normalized cost after 200 iterations " << at_200 << " px\n";
  EXPECT_NEAR(at_200, set.after_200, 0.02 * set.after_200);
  if (set.optimum > 0) {
    EXPECT_LE(at_200, 1.5 * set.optimum);
  }
  const double final_cost = ReprojectionStats(*tracks, cameras, points).normalized_cost_px;
  EXPECT_LE(final_cost, 1.25 * at_200) << "drifted between iterations 200 and 1000";
}

// The unwrap-mosaic boy (Rav-Acha et al.'s "Unwrap Mosaics") tracks a
// non-rigid scene: the incremental start fits it to 1.62 px, and minimizing
// the algebraic E from there sinks points toward camera centres at once (5.6 px
// after one iteration, 640 px after ten, a collapsed frame by 50). The
// safeguard stops at the first such step and returns the best iterate.
TEST(BilinearRealDataSafeguard, StopsBeforeTheNonRigidBoyCollapses) {
  const char* path = "unwrap_mosaic_boy/um_boy.measurements.txt";
  PSFM_REQUIRE_SHARED_DATA(path);
  Result<Tracks> tracks = testing::ReadSharedTracks(path);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  Cameras cameras;
  Points4 points;
  ASSERT_TRUE(RunIncrementalInitialization({}, *tracks, &cameras, &points).IsSolutionUsable());
  const double start = ReprojectionStats(*tracks, cameras, points).normalized_cost_px;
  BilinearOptions options;
  options.max_iterations = 1000;
  options.function_tolerance = 0;
  const BilinearSummary s = RunBilinear(options, *tracks, &cameras, &points);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.termination, Termination::kSafeguard);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_EQ(s.warnings.back().code, "reprojection_growth");
  EXPECT_FALSE(s.collapse.collapsed(options.trivial));
  const double final_cost = ReprojectionStats(*tracks, cameras, points).normalized_cost_px;
  EXPECT_LE(final_cost, start * (1 + 1e-12));
  EXPECT_DOUBLE_EQ(s.history.back().normalized_cost_px, final_cost);
  // Without it, the paper's iteration collapses (the measure of the issue).
  options.max_reprojection_growth = std::numeric_limits<double>::infinity();
  options.max_iterations = 50;
  const BilinearSummary plain = RunBilinear(options, *tracks, &cameras, &points);
  EXPECT_GT(plain.history.back().normalized_cost_px, 10 * start);
}

// after_200: measured with the defaults (conditioning every iteration,
// extrapolation, no reweighting, the safeguard, which never fires on these).
INSTANTIATE_TEST_SUITE_P(
    Sets, BilinearRealData,
    ::testing::Values(RealSet{"oxford_house/house.measurements.txt", 0.441660, 0.512},
                      RealSet{"oxford_corridor/corridor.measurements.txt", 0.272462, 0.3154},
                      RealSet{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.114493, 1.3103},
                      RealSet{"oxford_library/library.measurements.txt", 0, 0.2079},
                      RealSet{"oxford_merton1/merton_1.measurements.txt", 0, 0.1340},
                      RealSet{"bal_ladybug49/problem-49-7776-pre.txt.bz2", 0, 0.7136}),
    [](const auto& info) {
      std::string name = info.param.path;
      name = name.substr(name.find('/') + 1);
      name = name.substr(0, name.find('.'));
      for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

}  // namespace
}  // namespace psfm
