#include "psfm/eval/degeneracies.h"

#include <algorithm>

#include "support/degenerate_scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using testing::DegenerateKind;
using testing::MakeDegenerateScene;

std::vector<std::string> Codes(const DegeneracySummary& s) {
  std::vector<std::string> codes;
  for (const Warning& w : s.warnings) codes.push_back(w.code);
  return codes;
}

TEST(DetectDegeneracies, GeneralMotionRaisesNothing) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const DegeneracySummary s = DetectDegeneracies(MakeDegenerateScene(DegenerateKind::kGeneral, seed).tracks);
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front().message;
    ASSERT_FALSE(s.pairs.empty());
    for (const PairDiagnosis& d : s.pairs) {
      EXPECT_FALSE(d.homography);
      EXPECT_GT(d.gric_homography, d.gric_fundamental);
    }
  }
}

TEST(DetectDegeneracies, PlaneAndPureRotationAreToldApart) {
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    const DegeneracySummary planar = DetectDegeneracies(MakeDegenerateScene(DegenerateKind::kPlanar, seed).tracks);
    EXPECT_EQ(Codes(planar), std::vector<std::string>{"planar_scene"});
    const DegeneracySummary rotation =
        DetectDegeneracies(MakeDegenerateScene(DegenerateKind::kPureRotation, seed).tracks);
    EXPECT_EQ(Codes(rotation), std::vector<std::string>{"pure_rotation"});
    for (const PairDiagnosis& d : rotation.pairs) EXPECT_LT(d.eigen_spread, 0.05);
  }
}

TEST(DetectDegeneracies, ForwardMotionPutsTheEpipolesInTheImages) {
  const DegeneracySummary s = DetectDegeneracies(MakeDegenerateScene(DegenerateKind::kForwardMotion, 1).tracks);
  EXPECT_EQ(Codes(s), std::vector<std::string>{"forward_motion"});
  EXPECT_TRUE(std::all_of(s.pairs.begin(), s.pairs.end(),
                          [](const PairDiagnosis& d) { return d.epipole_inside; }));
}

TEST(DetectDegeneracies, RepeatedFramesAreNamedByLabel) {
  Tracks tracks = MakeDegenerateScene(DegenerateKind::kRepeatedFirst, 1).tracks;
  std::vector<FrameInfo> infos(8);
  for (int f = 0; f < 8; ++f) infos[f].label = 100 + f;
  tracks.set_frame_infos(infos);
  const DegeneracySummary s = DetectDegeneracies(tracks);
  EXPECT_EQ(Codes(s), std::vector<std::string>{"zero_baseline"});
  EXPECT_EQ(s.zero_baseline, (std::vector<std::pair<FrameIndex, FrameIndex>>{{0, 1}}));
  EXPECT_THAT(s.warnings[0].message, ::testing::HasSubstr("frames 100 and 101 are the same view"));
}

TEST(DegeneracyOptions, CheckNamesTheBadField) {
  DegeneracyOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  o.min_shared_tracks = 4;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("min_shared_tracks"));
}

}  // namespace
}  // namespace psfm
