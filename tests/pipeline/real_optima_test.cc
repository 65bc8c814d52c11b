// The default pipeline (`psfm reconstruct`, method auto: incremental start,
// bilinear, ORTHO bundle adjustment from the better of the two) on the shared
// real sets with a known optimum: the best projective optima published (Hong,
// Zach, Fitzgibbon, Cipolla, ECCV 2016, Table 7; normalized cost
// √(Σ‖r‖²/(2p)) in pixels) within 0.1 %, and on the Oxford sets that come
// with Oxford's own reconstruction (its `M_true`: the ground-truth points
// projected by the ground-truth cameras) at or below that reconstruction's
// cost. Skips when ../shared/data is absent.
#include <cmath>
#include <iostream>
#include <map>

#include "psfm/core/validation.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"
#include "support/test_support.h"

namespace psfm {
namespace {

struct RealOptimum {
  const char* path;
  double published;     // px, 0 = none
  const char* m_true;   // Oxford's reconstruction projected, or nullptr
};

// √(Σ‖x − m‖² / 2p) over the observations of `tracks`, m from the M_true
// matrix file (same layout, every entry present).
double CostOfOxfordReconstruction(const RawTracks& measured, const std::string& m_true_path) {
  Result<RawTracks> m_true = io::ReadRawTracks(m_true_path);
  EXPECT_TRUE(m_true.ok()) << m_true.status().ToString();
  std::map<std::pair<std::int32_t, std::int64_t>, Vec2> predicted;
  for (const RawObservation& o : m_true->observations) predicted[{o.frame, o.track}] = Vec2(o.x, o.y);
  double sum = 0.0;
  for (const RawObservation& o : measured.observations) {
    const auto it = predicted.find({o.frame, o.track});
    EXPECT_TRUE(it != predicted.end());
    sum += (it->second - Vec2(o.x, o.y)).squaredNorm();
  }
  return std::sqrt(sum / (2.0 * static_cast<double>(measured.observations.size())));
}

class RealOptima : public ::testing::TestWithParam<RealOptimum> {};

TEST_P(RealOptima, DefaultPipelineReachesTheBestKnownOptimum) {
  const RealOptimum set = GetParam();
  PSFM_REQUIRE_SHARED_DATA(set.path);
  Result<RawTracks> raw = io::ReadRawTracks(testing::SharedDataPath(set.path));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  ASSERT_TRUE(tracks.ok());
  Reconstruction result;
  const ReconstructionSummary summary = Reconstruct({}, *tracks, &result);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  ASSERT_EQ(summary.stages.back().name, "bundle_adjustment");
  EXPECT_EQ(summary.stages.back().method, "ortho");
  const double cost = summary.final_stats.normalized_cost_px;
  std::cout << set.path << ": " << summary.route << "; normalized cost " << cost << " px\n";
  if (set.published > 0) {
    EXPECT_LE(cost, set.published * 1.001);
  }
  if (set.m_true) {
    const double oxford = CostOfOxfordReconstruction(*raw, testing::SharedDataPath(set.m_true));
    std::cout << "  Oxford's own reconstruction: " << oxford << " px\n";
    EXPECT_LE(cost, oxford);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sets, RealOptima,
    ::testing::Values(
        RealOptimum{"oxford_house/house.measurements.txt", 0.441660, nullptr},
        RealOptimum{"oxford_corridor/corridor.measurements.txt", 0.272462, nullptr},
        RealOptimum{"oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", 1.114493, nullptr},
        RealOptimum{"oxford_library/library.measurements.txt", 0, "oxford_library/library.M_true.txt"},
        RealOptimum{"oxford_merton1/merton_1.measurements.txt", 0, "oxford_merton1/merton_1.M_true.txt"}),
    [](const auto& info) {
      std::string name = info.param.path;
      name = name.substr(0, name.find('/'));
      return name;
    });

}  // namespace
}  // namespace psfm
