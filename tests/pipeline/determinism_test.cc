// The same input and options give the same result, bit for bit, on 1 and 2
// threads and from run to run in one process (issue 9): report.json (times
// aside), cameras and points. psfm's own parallel steps reduce in index order;
// the Ceres stages run on one thread unless ReconstructionOptions::deterministic
// is false (core/parallel.h, CeresThreads).
#include <memory>
#include <vector>

#include "psfm/pipeline/reconstruct.h"
#include "psfm/presentation/report.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

// The report without its times, which are all that may differ.
io::Json WithoutTimes(const io::Json& json) {
  if (json.is_object()) {
    io::Json out = io::Json::MakeObject();
    for (const auto& [key, value] : json.as_object()) {
      if (key == "time_s" || key == "total_time_s") continue;
      out[key] = WithoutTimes(value);
    }
    return out;
  }
  if (json.is_array()) {
    io::Json out = io::Json::MakeArray();
    for (const io::Json& value : json.as_array()) out.push_back(WithoutTimes(value));
    return out;
  }
  return json;
}

struct Outcome {
  io::Json report;
  Reconstruction result;
};

Outcome Reconstructed(const Tracks& tracks, ReconstructionOptions options, int threads) {
  options.num_threads = threads;
  Outcome run;
  const ReconstructionSummary summary = Reconstruct(options, tracks, &run.result);
  EXPECT_TRUE(summary.success) << summary.message;
  run.report = WithoutTimes(MakeReport(io::Json::MakeObject(), ValidationSummary(), summary, &run.result));
  return run;
}

void ExpectIdentical(const Outcome& a, const Outcome& b) {
  EXPECT_TRUE(a.report == b.report) << a.report.Dump(-1).substr(0, 400) << "\n"
                                    << b.report.Dump(-1).substr(0, 400);
  ASSERT_EQ(a.result.cameras.size(), b.result.cameras.size());
  for (std::size_t f = 0; f < a.result.cameras.size(); ++f) {
    EXPECT_TRUE((a.result.cameras[f].array() == b.result.cameras[f].array()).all()) << "frame " << f;
  }
  // NaN columns (tracks without a point) compare unequal; compare their pattern.
  EXPECT_TRUE((a.result.points.array() == b.result.points.array() ||
               (a.result.points.array().isNaN() && b.result.points.array().isNaN()))
                  .all());
}

TEST(Determinism, OneAndTwoThreadsAndRepeatedRunsAgreeBitForBit) {
  RingSceneOptions ring;
  ring.num_frames = 24;
  ring.num_tracks = 300;
  ring.visible_fraction = 0.3;
  ring.outlier_fraction = 0.05;
  ring.outlier_px = 30;
  const SyntheticScene missing = MakeRingScene(ring, 8);
  SelfCalibrationSceneOptions general;
  const SyntheticScene complete = MakeSelfCalibrationScene(general, 8);

  struct Case {
    const char* name;
    const Tracks* tracks;
    ReconstructionOptions options;
  };
  std::vector<Case> cases(6);
  cases[0] = {"missing data, outliers removed", &missing.tracks, {}};
  cases[0].options.outliers.remove = true;
  cases[1] = {"complete data, metric upgrade", &complete.tracks, {}};
  cases[1].options.metric = true;
  cases[2] = {"random start (pOSE)", &complete.tracks, {}};
  cases[2].options.initialization = "random";
  cases[3] = {"free gauge, iterative Schur", &missing.tracks, {}};
  cases[3].options.method = "ba";
  cases[3].options.bundle_adjustment.gauge = Gauge::kFree;
  cases[3].options.bundle_adjustment.linear_solver = BundleLinearSolver::kIterativeSchur;
  // Lens blocks beside the cameras (issue "Real lenses"): their relative
  // addresses must not order the reduced system.
  cases[4] = {"lenses per frame", &missing.tracks, {}};
  cases[4].options.distortion = "per-frame";
  cases[5] = {"one lens, outliers removed", &missing.tracks, {}};
  cases[5].options.distortion = "shared";
  cases[5].options.outliers.remove = true;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Outcome one = Reconstructed(*c.tracks, c.options, 1);
    // Other allocations in between, so that the second run's blocks land at
    // other addresses (Ceres orders parameter blocks by address).
    std::vector<std::unique_ptr<double[]>> clutter;
    for (int k = 1; k < 200; ++k) clutter.emplace_back(new double[static_cast<std::size_t>(k * 7)]);
    const Outcome two = Reconstructed(*c.tracks, c.options, 2);
    const Outcome again = Reconstructed(*c.tracks, c.options, 1);
    ExpectIdentical(one, two);
    ExpectIdentical(one, again);
  }
}

}  // namespace
}  // namespace psfm
