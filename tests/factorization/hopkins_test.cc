// Both factorization methods on every rigid motion group of Hopkins 155 (real,
// complete tracks). The full table of results is in docs/benchmarks.md
// (bench_hopkins_factorization).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/io/matrix_format.h"
#include "support/test_support.h"

namespace psfm {
namespace {

TEST(Hopkins155, BothMethodsRunOnEveryGroupAndImproveOrWarn) {
  PSFM_REQUIRE_SHARED_DATA("hopkins155/README.txt");
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(testing::SharedDataPath("hopkins155"))) {
    if (e.path().filename().string().find(".measurements.txt") != std::string::npos) {
      files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 90u);
  // Every fourth group under the sanitizers (300 s for all of them there).
  const std::size_t stride = testing::kSanitizedBuild ? 4 : 1;
  std::vector<double> ratios;  // factorization / sturm-triggs final normalized cost
  for (std::size_t i = 0; i < files.size(); i += stride) {
    const std::string& file = files[i];
    Result<RawTracks> raw = io::ReadMatrix(file);
    ASSERT_TRUE(raw.ok()) << raw.status().ToString();
    Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
    ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
    ASSERT_TRUE(tracks->complete()) << file;
    double cost[2];
    for (int method = 0; method < 2; ++method) {
      ProjectiveFactorizationOptions options;
      options.max_iterations = 150;
      options.record_reprojection_errors = false;
      Cameras cameras;
      Points4 points;
      const ProjectiveFactorizationSummary s =
          method == 0 ? RunSturmTriggs(options, *tracks, &cameras, &points)
                      : RunConvergentFactorization(options, *tracks, &cameras, &points);
      ASSERT_TRUE(s.IsSolutionUsable()) << file << ": " << s.message;
      const ErrorStats stats = ReprojectionStats(*tracks, cameras, points);
      ASSERT_EQ(stats.invalid, 0) << file;
      ASSERT_TRUE(std::isfinite(stats.normalized_cost_px)) << file;
      cost[method] = stats.normalized_cost_px;
      EXPECT_LT(s.final_cost, s.initial_cost) << file << " " << s.BriefReport();
      if (method == 1) {
        for (std::size_t k = 1; k < s.history.size(); ++k) {
          ASSERT_LE(s.history[k].cost, s.history[k - 1].cost * (1 + 1e-12)) << file;
        }
      }
    }
    ratios.push_back(cost[1] / cost[0]);
  }
  // The two methods minimize the same algebraic error under different
  // constraints and land on nearly the same reprojection error. Measured
  // (150 iterations, unit depths): median ratio 1.000, 90 of 93 groups within
  // 25 %; the outliers are groups where minimizing the algebraic error moves
  // away from the geometric optimum (e.g. cars4_g1, where F drifts toward a
  // trivial solution, reported as such).
  if (stride != 1) return;  // the statistics below are over all the groups
  std::sort(ratios.begin(), ratios.end());
  const double median = ratios[ratios.size() / 2];
  const auto within = std::count_if(ratios.begin(), ratios.end(),
                                    [](double r) { return std::abs(r - 1) <= 0.25; });
  std::cout << "median ratio " << median << ", within 25 %: " << within << " of " << ratios.size() << "\n";
  EXPECT_NEAR(median, 1.0, 0.02);
  EXPECT_GE(within, static_cast<long>(0.9 * ratios.size()));
}

}  // namespace
}  // namespace psfm
