#include "psfm/io/ply_writer.h"

#include "psfm/io/text_input.h"
#include "support/test_support.h"

namespace psfm::io {
namespace {

TEST(PlyWriter, WritesFinitePointsAndCountsTheRest) {
  Points4 X(4, 3);
  X.col(0) << 2, 4, 6, 2;
  X.col(1) << 1, 1, 1, 0;  // at infinity
  X.col(2) << 0.5, -1, 3, 1;
  PlyWriteSummary summary;
  const std::string text = FormatPly(X, {10, 11, 12}, &summary);
  EXPECT_EQ(summary.written, 2);
  EXPECT_EQ(summary.skipped, 1);
  EXPECT_THAT(text, ::testing::HasSubstr("element vertex 2\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("comment 1 points at infinity"));
  EXPECT_THAT(text, ::testing::HasSubstr("\n1 2 3 10\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("\n0.5 -1 3 12\n"));
}

TEST(PlyWriter, CommentsAndCameraCentresAfterThePoints) {
  Points4 X(4, 1);
  X.col(0) << 2, 4, 6, 2;
  PlyExtras extras;
  extras.comments = {"metric frame\nsecond line"};
  extras.camera_centres = {Vec3(0, 0, -5), Vec3(NAN, 0, 0), Vec3(1, 0, -5)};
  const std::string text = FormatPly(X, {7}, nullptr, extras);
  EXPECT_THAT(text, ::testing::HasSubstr("comment metric frame second line\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("the last 2 vertices are camera centres"));
  EXPECT_THAT(text, ::testing::HasSubstr("element vertex 3\n"));
  EXPECT_THAT(text, ::testing::EndsWith("end_header\n1 2 3 7\n0 0 -5 -1\n1 0 -5 -1\n"));
}

TEST(PlyWriter, LabelCountMustMatch) {
  EXPECT_THROW(FormatPly(Points4::Zero(4, 2), {1}), UsageError);
}

TEST(PlyWriter, UnwritablePathIsAnIoError) {
  const Status s = WritePly("/nonexistent-folder/x.ply", Points4::Zero(4, 1), {});
  EXPECT_EQ(s.code(), Status::Code::kIoError);
}

}  // namespace
}  // namespace psfm::io
