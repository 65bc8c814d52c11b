#include "psfm/io/cameras_format.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm {
namespace {

Cameras AwkwardCameras(int n) {
  // Values whose shortest decimal form is long, tiny, huge or negative.
  std::normal_distribution<double> g;
  Cameras cameras(n);
  for (Mat34& M : cameras)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = g(testing::Rng()) * std::pow(10.0, 20 * g(testing::Rng()));
  cameras[0](0, 0) = 0.1;
  cameras[0](0, 1) = -0.0;
  cameras[0](0, 2) = std::numeric_limits<double>::denorm_min();
  cameras[0](0, 3) = std::numeric_limits<double>::max();
  return cameras;
}

bool BitwiseEqual(const Cameras& a, const Cameras& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 12) != 0) return false;
  }
  return true;
}

TEST(CamerasFormat, RoundTripsBitForBit) {
  const Cameras cameras = AwkwardCameras(7);
  const std::string text = io::FormatCameras(cameras, "two lines\nof comment");
  EXPECT_EQ(text.rfind("# two lines\n# of comment\n", 0), 0u) << text;
  const Result<Cameras> back = io::ParseCameras(text, "mem");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(BitwiseEqual(*back, cameras));
}

TEST(CamerasFormat, RoundTripsThroughAFile) {
  const Cameras cameras = AwkwardCameras(3);
  const std::string path = testing::TempDir("cameras") + "/cameras.txt";
  ASSERT_TRUE(io::WriteCameras(path, cameras).ok());
  const Result<Cameras> back = io::ReadCameras(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(BitwiseEqual(*back, cameras));
}

TEST(CamerasFormat, AcceptsCommentsBlankLinesCommasAndCrlf) {
  const std::string text =
      "# header\r\n\r\n1 2 3 4   # trailing comment\r\n5,6,7,8\r\n  # between rows\r\n"
      "9\t10 11 12\r\n";
  const Result<Cameras> cameras = io::ParseCameras(text, "mem");
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  ASSERT_EQ(cameras->size(), 1u);
  EXPECT_EQ((*cameras)[0](1, 2), 7.0);
  EXPECT_EQ((*cameras)[0](2, 0), 9.0);
}

TEST(CamerasFormat, ReadsTheOxfordHouseCameras) {
  PSFM_REQUIRE_SHARED_DATA("oxford_house/house_cameras.txt");
  const Result<Cameras> cameras = io::ReadCameras(testing::SharedDataPath("oxford_house/house_cameras.txt"));
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  ASSERT_EQ(cameras->size(), 10u);
  EXPECT_EQ((*cameras)[0](0, 0), -667.1324398703852);
  EXPECT_EQ((*cameras)[0](2, 3), 0.01697770977562782);
  EXPECT_EQ((*cameras)[1](0, 0), -575.7095077136132);
  // And writes them back to the same doubles.
  const Result<Cameras> again = io::ParseCameras(io::FormatCameras(*cameras), "mem");
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(BitwiseEqual(*again, *cameras));
}

void ExpectError(const std::string& text, const std::string& located, const std::string& what) {
  const Result<Cameras> cameras =
      io::ParseCameras(text, located.rfind("par.txt", 0) == 0 ? "par.txt" : "cams.txt");
  ASSERT_FALSE(cameras.ok()) << "accepted:\n" << text;
  EXPECT_EQ(cameras.status().code(), Status::Code::kInvalidInput);
  EXPECT_THAT(cameras.status().message(), ::testing::HasSubstr(located));
  EXPECT_THAT(cameras.status().message(), ::testing::HasSubstr(what));
}

TEST(CamerasFormat, MalformedInputNamesTheLine) {
  const std::string good = "1 2 3 4\n5 6 7 8\n9 10 11 12\n";
  ExpectError("# c\n1 2 3 4\n5 6 7\n9 10 11 12\n", "cams.txt:3:", "expected 4 values, found 3");
  ExpectError("1 2 3 4 5\n", "cams.txt:1:", "found 5");
  ExpectError(good + "1 2 x 4\n", "cams.txt:4:", "not a number: 'x'");
  ExpectError(good + "1 2 3 4\n1 nan 3 4\n", "cams.txt:5:", "not finite");
  ExpectError("1 2 3 inf\n", "cams.txt:1:", "not finite");
  ExpectError(good + "1 2 3 4\n\n5 6 7 8\n# end\n", "cams.txt:", "ends inside camera 1 (begun at line 4): 2 of 3 rows");
  ExpectError("", "cams.txt", "no camera");
  ExpectError("# only a comment\n", "cams.txt", "no camera");
}

// Middlebury's calibration (templeR_par.txt): P = K [R | t] per line.
TEST(CamerasFormat, ReadsMiddleburyCalibration) {
  const std::string text =
      "2\n"
      "a.png 100 0 50 0 110 40 0 0 1  1 0 0 0 1 0 0 0 1  0.5 -1 3\n"
      "b.png 100 0 50 0 110 40 0 0 1  0 -1 0 1 0 0 0 0 1  1 2 4\n";
  const Result<Cameras> cameras = io::ParseCameras(text, "par.txt");
  ASSERT_TRUE(cameras.ok()) << cameras.status().ToString();
  ASSERT_EQ(cameras->size(), 2u);
  Mat3 K;
  K << 100, 0, 50, 0, 110, 40, 0, 0, 1;
  Mat34 Rt;
  Rt << 0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 4;
  EXPECT_TRUE((*cameras)[1].isApprox(K * Rt, 1e-15));
  EXPECT_DOUBLE_EQ((*cameras)[0](0, 3), 100 * 0.5 + 50 * 3);
  const std::string path = testing::TempDir("middlebury") + "/par.txt";
  ASSERT_TRUE(io::WriteStringToFile(path, text).ok());
  const Result<std::vector<std::string>> names = io::ReadCameraNames(path);
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(*names, (std::vector<std::string>{"a.png", "b.png"}));
  const std::string plain = testing::TempDir("plain") + "/cams.txt";
  ASSERT_TRUE(io::WriteStringToFile(plain, "1 2 3 4\n5 6 7 8\n9 10 11 12\n").ok());
  EXPECT_TRUE(io::ReadCameraNames(plain)->empty());
  ExpectError("3\na.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n", "par.txt", "says 3 cameras, the file has 1");
  ExpectError("1\na.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 x\n", "par.txt:2:", "value 21 is not a finite number");
  // A count too large for an integer (found by fuzz/cameras_fuzzer.cc, which
  // met the undefined conversion to long long).
  const std::string camera = "a.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n";
  ExpectError("2e120\n" + camera, "par.txt:1:", "expected the number of cameras");
  ExpectError("nan\n" + camera, "par.txt:1:", "expected the number of cameras");
}

TEST(CamerasFormat, MissingFileIsAnIoError) {
  const Result<Cameras> cameras = io::ReadCameras(testing::TempDir("none") + "/absent.txt");
  ASSERT_FALSE(cameras.ok());
  EXPECT_EQ(cameras.status().code(), Status::Code::kIoError);
}

}  // namespace
}  // namespace psfm
