#include "psfm/presentation/report.h"

#include "support/test_support.h"

namespace psfm {
namespace {

TEST(Report, HasEveryDocumentedFieldAndNullForNonFinite) {
  std::vector<Observation> obs;
  for (int f = 0; f < 2; ++f)
    for (int j = 0; j < 3; ++j) obs.push_back({1.0 * j, 2.0 * f, f, j});
  const Tracks tracks(2, 3, obs);
  ValidationSummary validation;
  validation.dropped_tracks = 4;
  validation.dropped_observations = 5;
  validation.weak_frames = {1};
  ReconstructionSummary summary;
  StageSummary stage;
  stage.name = "initialization";
  stage.method = "affine";
  stage.termination = Termination::kClosedForm;
  IterationRecord r;
  r.iteration = 0;
  r.cost = 2.5;
  stage.history.push_back(r);
  summary.stages.push_back(stage);
  summary.final_stats.mean_px = 0.25;
  summary.warnings.push_back({"missing_data", "m"});
  summary.success = true;

  const io::Json input = MakeInputReport(tracks, validation, "in.txt", "matrix");
  const io::Json report = MakeReport(input, validation, summary);
  const io::Json& in = report.at("input");
  EXPECT_EQ(in.at("frames").as_number(), 2);
  EXPECT_EQ(in.at("tracks").as_number(), 3);
  EXPECT_EQ(in.at("observations").as_number(), 6);
  EXPECT_EQ(in.at("missing_fraction").as_number(), 0);
  EXPECT_EQ(in.at("dropped_tracks").as_number(), 4);
  EXPECT_EQ(in.at("dropped_observations").as_number(), 5);
  EXPECT_EQ(in.at("track_length_histogram")[0].at("length").as_number(), 2);
  EXPECT_EQ(in.at("track_length_histogram")[0].at("tracks").as_number(), 3);
  const io::Json& s = report.at("stages")[0];
  EXPECT_EQ(s.at("termination").as_string(), "closed_form");
  EXPECT_EQ(s.at("history")[0].at("cost").as_number(), 2.5);
  EXPECT_TRUE(s.at("history")[0].at("normalized_cost_px").is_null());  // NaN -> null
  EXPECT_EQ(report.at("final").at("mean_error_px").as_number(), 0.25);
  EXPECT_FALSE(report.at("final").contains("resected"));
  // Validation's warnings come first.
  const io::Json& warnings = report.at("warnings");
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_EQ(warnings[0].at("code").as_string(), "weak_frames");
  EXPECT_EQ(warnings[1].at("code").as_string(), "dropped_input");
  EXPECT_EQ(warnings[2].at("code").as_string(), "missing_data");
  EXPECT_TRUE(report.at("total_time_s").is_number());
  // What is written parses back to the same document.
  Result<io::Json> back = io::Json::Parse(report.Dump(2));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, report);
}

}  // namespace
}  // namespace psfm
