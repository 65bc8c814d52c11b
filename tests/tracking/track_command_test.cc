// `psfm track` end to end: a ray-cast sequence to a track file that
// `psfm info` and `psfm reconstruct` read, its picture, and usage errors.
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "psfm/io/json.h"
#include "psfm/io/text_input.h"
#include "support/test_support.h"
#include "tracking/support/rendered_sequence.h"

namespace psfm::cli {
namespace {

using ::testing::HasSubstr;

struct Output {
  int code;
  std::string out, err;
};

Output RunCli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = Run(args, out, err);
  return {code, out.str(), err.str()};
}

TEST(TrackCommand, TracksThatReconstructToSubpixelError) {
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
  r = RunCli({"track", testing::TempDir("track_absent") + "/none", "--out", "t.txt"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_THAT(r.err, HasSubstr("no such file or folder"));
}

}  // namespace
}  // namespace psfm::cli
