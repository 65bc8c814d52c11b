#include "psfm/presentation/outputs.h"

#include <filesystem>

#include "psfm/io/cameras_format.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ::testing::HasSubstr;

// Three frames seeing four tracks; track 3's point is at infinity.
struct FakeRun {
  Tracks tracks;
  ReconstructionSummary summary;
  Reconstruction reconstruction;
};

FakeRun MakeRun() {
  std::vector<Observation> obs;
  for (int f = 0; f < 3; ++f) {
    for (int j = 0; j < 4; ++j) obs.push_back({10.0 * j + f, 5.0 * f + j, f, j});
  }
  FakeRun run{Tracks(3, 4, obs), {}, {}};
  Mat34 P = Mat34::Zero();
  P.leftCols<3>().setIdentity();
  run.reconstruction.cameras = {P, P, P};
  run.reconstruction.points.resize(4, 4);
  run.reconstruction.points << 1, 2, 3, 4,  //
      1, 1, 2, 2,                           //
      1, 1, 1, 1,                           //
      1, 1, 1, 0;
  run.summary.success = true;
  return run;
}

OutputOptions Options(const std::string& dir) {
  OutputOptions options;
  options.out_dir = dir;
  options.input_source = "in.txt";
  options.input_format = "matrix";
  return options;
}

TEST(Outputs, WritesTheFilesAndSaysWhatItWrote) {
  const std::string dir = testing::TempDir("outputs") + "/new/folder";
  FakeRun run = MakeRun();
  OutputsWritten written;
  ASSERT_TRUE(WriteReconstructionOutputs(Options(dir), run.tracks, &run.summary, run.reconstruction,
                                         &written)
                  .ok());
  EXPECT_EQ(written.report, dir + "/report.json");
  EXPECT_EQ(written.cameras, dir + "/cameras.txt");
  EXPECT_EQ(written.points, dir + "/points.ply");
  EXPECT_EQ(written.ply.written, 3);
  EXPECT_EQ(written.ply.skipped, 1);
  EXPECT_EQ(written.pictures.size(), 3u);
  EXPECT_TRUE(written.distortion.empty() && written.outliers.empty() && written.colmap_dir.empty());
  EXPECT_EQ(written.BriefReport(), dir + "/report.json, " + dir + "/cameras.txt, " + dir +
                                       "/points.ply (3 points, 1 at infinity left out), " +
                                       dir + "/convergence.svg, " + dir + "/visibility.svg, " +
                                       dir + "/residuals.svg");
  Result<Cameras> cameras = io::ReadCameras(written.cameras);
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  EXPECT_EQ(cameras->size(), 3u);
  Result<std::string> report = io::ReadFileToString(written.report);
  ASSERT_TRUE(report.ok());
  EXPECT_THAT(*report, HasSubstr("\"source\": \"in.txt\""));
}

TEST(Outputs, OutliersAreListedByTheInputsLabelsAndLeftOutOfTheFittedTracks) {
  const std::string dir = testing::TempDir("outliers");
  FakeRun run = MakeRun();
  // Frame 0's of track 1, frame 1's of track 2: both tracks keep two views.
  run.reconstruction.removed_observations = {1, 6};
  run.summary.has_outliers = true;
  const Tracks fitted = FittedTracks(run.tracks, run.reconstruction);
  EXPECT_EQ(fitted.num_observations(), run.tracks.num_observations() - 2);
  EXPECT_EQ(FittedTracks(run.tracks, Reconstruction()).num_observations(),
            run.tracks.num_observations());
  OutputsWritten written;
  ASSERT_TRUE(WriteReconstructionOutputs(Options(dir), run.tracks, &run.summary, run.reconstruction,
                                         &written)
                  .ok());
  EXPECT_EQ(written.outliers, dir + "/outliers.txt");
  Result<std::string> text = io::ReadFileToString(written.outliers);
  ASSERT_TRUE(text.ok());
  const Observation& o = run.tracks.observation(6);
  EXPECT_THAT(*text, HasSubstr("\n" + std::to_string(o.frame) + " " + std::to_string(o.track) + " "));
  EXPECT_THAT(written.BriefReport(), HasSubstr(", " + dir + "/outliers.txt"));
}

TEST(Outputs, AFailedRunGetsItsReportOnly) {
  const std::string dir = testing::TempDir("failed");
  FakeRun run = MakeRun();
  run.summary.success = false;
  run.summary.message = "no luck";
  OutputOptions options = Options(dir);
  options.colmap_dir = dir + "/colmap";
  OutputsWritten written;
  ASSERT_TRUE(WriteReconstructionOutputs(options, run.tracks, &run.summary, run.reconstruction,
                                         &written)
                  .ok());
  EXPECT_EQ(written.report, dir + "/report.json");
  EXPECT_TRUE(written.cameras.empty() && written.points.empty() && written.pictures.empty());
  EXPECT_FALSE(testing::PathExists(dir + "/cameras.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/colmap"));
  EXPECT_TRUE(run.summary.warnings.empty());
}

TEST(Outputs, AColmapModelOfAProjectiveResultIsAWarningInTheReport) {
  const std::string dir = testing::TempDir("colmap");
  FakeRun run = MakeRun();
  OutputOptions options = Options(dir);
  options.colmap_dir = dir + "/colmap";
  options.ground_truth = io::Json::MakeObject();
  (*options.ground_truth)["error"] = "made up";
  OutputsWritten written;
  ASSERT_TRUE(WriteReconstructionOutputs(options, run.tracks, &run.summary, run.reconstruction,
                                         &written)
                  .ok());
  ASSERT_EQ(written.warnings.size(), 1u);
  EXPECT_EQ(written.warnings[0].code, "colmap_not_written");
  ASSERT_EQ(run.summary.warnings.size(), 1u);  // appended to the summary, for the report
  EXPECT_EQ(run.summary.warnings[0].code, "colmap_not_written");
  Result<std::string> report = io::ReadFileToString(written.report);
  ASSERT_TRUE(report.ok());
  EXPECT_THAT(*report, HasSubstr("colmap_not_written"));
  EXPECT_THAT(*report, HasSubstr("\"ground_truth\""));
  EXPECT_THAT(*report, HasSubstr("made up"));
  EXPECT_TRUE(written.colmap_dir.empty());
}

TEST(Outputs, AFileThatCannotBeWrittenIsAnIoErrorNamingIt) {
  const std::string dir = testing::TempDir("unwritable");
  FakeRun run = MakeRun();
  OutputOptions options = Options(dir);
  options.report_path = dir + "/no/such/folder/report.json";
  OutputsWritten written;
  const Status s =
      WriteReconstructionOutputs(options, run.tracks, &run.summary, run.reconstruction, &written);
  EXPECT_EQ(s.code(), Status::Code::kIoError);
  EXPECT_THAT(s.message(), HasSubstr(options.report_path));
  EXPECT_FALSE(testing::PathExists(dir + "/cameras.txt"));

  // A file where the folder should be.
  ASSERT_TRUE(io::WriteStringToFile(dir + "/file", "").ok());
  const Status folder = WriteReconstructionOutputs(Options(dir + "/file/out"), run.tracks,
                                                   &run.summary, run.reconstruction, &written);
  EXPECT_EQ(folder.code(), Status::Code::kIoError);
  EXPECT_THAT(folder.message(), HasSubstr(dir + "/file/out: cannot create the output folder"));
}

TEST(Outputs, OptionsAreChecked) {
  std::string why;
  EXPECT_TRUE(Options("out").Check(&why));
  OutputOptions options = Options("out");
  options.input_source.clear();
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("OutputOptions: input_source"));
  options = Options("out");
  options.ground_truth = io::Json(1.0);
  EXPECT_FALSE(options.Check(&why));
  EXPECT_THAT(why, HasSubstr("ground_truth"));
  FakeRun run = MakeRun();
  OutputsWritten written;
  EXPECT_THROW(
      WriteReconstructionOutputs(options, run.tracks, &run.summary, run.reconstruction, &written),
      UsageError);
  EXPECT_THROW(WriteReconstructionOutputs(Options("out"), run.tracks, &run.summary,
                                          run.reconstruction, nullptr),
               UsageError);
}

}  // namespace
}  // namespace psfm
