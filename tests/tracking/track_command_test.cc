// `psfm track` end to end: a ray-cast sequence to a track file that
// `psfm info` and `psfm reconstruct` read, its picture, and usage errors.
#include <filesystem>
#include <iostream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "psfm/io/json.h"
#include "psfm/io/text_input.h"
#include "support/run_cli.h"
#include "support/test_support.h"
#include "tracking/support/rendered_sequence.h"

namespace psfm::cli {
namespace {

using ::testing::HasSubstr;

using Output = testing::CliOutput;
using testing::RunCli;

// Images -> tracks -> reconstruction within 1 px and the true cameras within 5 %.
TEST(TrackCommand, TracksReconstructToTheTrueCameras) {
  testing::RenderedSequenceOptions render;
  render.num_frames = 8;
  render.width = 320;
  render.height = 240;
  render.focal_px = 300;
  const testing::RenderedSequence truth = testing::RenderSequence(render, 5);
  const std::string dir = testing::TempDir("track_cli");
  const std::string images = dir + "/images";
  std::filesystem::create_directories(images);
  for (std::size_t f = 0; f < truth.images.size(); ++f) {
    ASSERT_TRUE(cv::imwrite(images + "/" + std::to_string(100 + f) + ".png", truth.images[f]));
  }
  const std::string tracks = dir + "/tracks.txt";
  Output r = RunCli({"track", images, "--out", tracks, "--min-track-length", "4", "--drop-last",
                     "1", "--draw", dir + "/tracks.png"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("8 frames (320x240)"));
  EXPECT_THAT(r.out, HasSubstr("kept: "));
  const cv::Mat picture = cv::imread(dir + "/tracks.png");
  EXPECT_EQ(picture.cols, 320);

  r = RunCli({"info", tracks});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("frames        8"));

  r = RunCli({"reconstruct", tracks, "--quiet", "--out", dir + "/out"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  Result<std::string> text = io::ReadFileToString(dir + "/out/report.json");
  ASSERT_TRUE(text.ok());
  const Result<io::Json> report = io::Json::Parse(*text);
  ASSERT_TRUE(report.ok());
  EXPECT_LT(report->at("final").at("normalized_cost_px").as_number(), 0.5);

  // The true cameras as Middlebury writes them (K = I, [R | t] = P), listed
  // in reverse: --ground-truth finds each frame's camera by its image name.
  std::ostringstream par;
  par.precision(17);
  par << truth.cameras.size() << "\n";
  for (std::size_t k = truth.cameras.size(); k-- > 0;) {
    const Mat34& P = truth.cameras[k];
    par << 100 + k << ".png 1 0 0 0 1 0 0 0 1";
    for (int r = 0; r < 3; ++r) par << " " << P(r, 0) << " " << P(r, 1) << " " << P(r, 2);
    par << " " << P(0, 3) << " " << P(1, 3) << " " << P(2, 3) << "\n";
  }
  ASSERT_TRUE(io::WriteStringToFile(dir + "/par.txt", par.str()).ok());
  r = RunCli({"reconstruct", tracks, "--quiet", "--ground-truth", dir + "/par.txt", "--out", dir + "/gt"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  text = io::ReadFileToString(dir + "/gt/report.json");
  const Result<io::Json> gt = io::Json::Parse(*text);
  ASSERT_TRUE(gt.ok());
  const double centre_error = gt->at("ground_truth").at("camera_centre_error_rel").as_number();
  std::cout << "camera centre error after the 4 x 4 alignment: " << centre_error << "\n";
  EXPECT_LT(centre_error, 0.05);
}

// The dinosaur end to end (issue 8's measurement): images -> `psfm track` ->
// `psfm reconstruct`, against Oxford's cameras after the 4 x 4 alignment.
//  - --remove-outliers takes a minority of the KLT tracks' observations (their
//    drifted and mismatched tail) and bounds the rest. The free projective
//    model's centres are not compared: they sit where the tracks' persistent
//    errors put the weakly held cameras, 5 % or 12 % from one tracker setting
//    to the next (docs/turntable.md).
//  - --motion turntable holds them: within 5 % of Oxford's, with and without
//    the outlier removal, its angles 10 degrees apart as the turntable turned.
TEST(TrackCommand, DinosaurTracksReconstructOnATurntable) {
  PSFM_REQUIRE_SHARED_DATA("oxford_dinosaur_images/dino_cameras.txt");
  const std::string images = testing::SharedDataPath("oxford_dinosaur_images");
  const std::string dir = testing::TempDir("track_dinosaur");
  const std::string tracks = dir + "/dino.tracks";
  Output r = RunCli({"track", images, "--out", tracks, "--min-track-length", "3", "--drop-last",
                     "0", "--quiet"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  auto run = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"reconstruct", tracks, "--quiet", "--ground-truth",
                                     images + "/dino_cameras.txt", "--out", dir + "/" + out};
    args.insert(args.end(), extra.begin(), extra.end());
    const Output o = RunCli(args);
    EXPECT_EQ(o.code, kExitOk) << o.err;
    Result<std::string> text = io::ReadFileToString(dir + "/" + out + "/report.json");
    EXPECT_TRUE(text.ok());
    return *io::Json::Parse(*text);
  };
  auto centres = [](const io::Json& report) {
    return report.at("ground_truth").at("camera_centre_error_rel").as_number();
  };
  const io::Json plain = run("plain", {});
  const io::Json robust = run("robust", {"--remove-outliers"});
  const io::Json turntable = run("turntable", {"--motion", "turntable"});
  const io::Json both = run("both", {"--motion", "turntable", "--remove-outliers"});
  const double all = plain.at("final").at("observations").as_number();
  const double removed = robust.at("outliers").at("observations_removed").as_number();
  std::cout << plain.at("input").at("tracks").as_number() << " tracks; " << removed << " of "
            << all << " observations removed; camera centres: free " << centres(plain) << ", "
            << centres(robust) << " without outliers; turntable " << centres(turntable) << ", "
            << centres(both) << " without outliers\n";
  EXPECT_GE(plain.at("input").at("tracks").as_number(), 500);
  EXPECT_LE(plain.at("final").at("mean_error_px").as_number(), 1.0);
  EXPECT_GT(removed, 0.01 * all);
  EXPECT_LT(removed, 0.15 * all);
  EXPECT_LE(robust.at("final").at("max_error_px").as_number(),
            robust.at("outliers").at("threshold_px").as_number() * 1.5);
  for (const io::Json* report : {&turntable, &both}) {
    ASSERT_TRUE(report->contains("turntable"));
    EXPECT_TRUE(report->at("turntable").at("success").as_bool());
    EXPECT_LT(centres(*report), 0.05);
    EXPECT_LE(report->at("final").at("mean_error_px").as_number(), 1.0);
    const io::Json& angles = report->at("turntable").at("angles_deg");
    ASSERT_EQ(angles.size(), 36u);
    for (std::size_t f = 1; f < angles.size(); ++f) {
      EXPECT_NEAR(angles[f].as_number() - angles[f - 1].as_number(), 10.0, 0.5) << "frame " << f;
    }
  }
}

TEST(TrackCommand, UsageErrors) {
  Output r = RunCli({"track", "somewhere"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--out TRACKS"));
  r = RunCli({"track", "somewhere", "--out", "t.txt", "--guide", "orb"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--guide must be sift or none"));
  r = RunCli({"track", "somewhere", "--out", "t.txt", "--format", "bal"});
  EXPECT_EQ(r.code, kExitUsage);
  r = RunCli({"track", "somewhere", "--out", "t.txt", "--window", "4"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("window_px"));
  r = RunCli({"reconstruct", "t.txt", "--motion", "circle"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("--motion must be general or turntable"));
  r = RunCli({"track", testing::TempDir("track_absent") + "/none", "--out", "t.txt"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("no such file or folder"));
}

}  // namespace
}  // namespace psfm::cli
