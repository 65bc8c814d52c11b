#include "psfm/screening/degeneracies.h"

#include <algorithm>

#include "psfm/synthetic/scenes.h"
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

TEST(DetectDegeneracies, AVideoRingIsNeitherAPlaneNorForwardMotion) {
  // The first 100 frames of a 1000-frame ring (0.36° of azimuth a frame,
  // the elevation jittering, the cameras round a ball of points that fills
  // the central 40 % of the image): the pairs tested are 10 frames apart. Their
  // 8-point F lies 4-8 px off the tracks, whose noise is 0.5 px, in the basin
  // of a minimum with the epipole inside the image; that F gave planar_scene
  // and forward_motion here.
  RingSceneOptions ring;
  ring.num_frames = 1000;
  ring.num_tracks = 50000;
  ring.visible_fraction = 0.02;
  const SyntheticScene scene = MakeRingScene(ring, 1);
  std::vector<Observation> kept;
  for (const Observation& o : scene.tracks.observations()) {
    if (o.frame < 100) kept.push_back(o);
  }
  const Tracks tracks(100, ring.num_tracks, std::move(kept));
  const DegeneracySummary s = DetectDegeneracies(tracks);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front().message;
  ASSERT_FALSE(s.pairs.empty());
  for (const PairDiagnosis& d : s.pairs) {
    EXPECT_FALSE(d.homography) << d.first << "-" << d.second;
    EXPECT_FALSE(d.epipole_inside) << d.first << "-" << d.second;
    // Sampson's distance has one degree of freedom: its median is 0.67 σ.
    EXPECT_LT(d.fundamental_error_px, 0.6745 * 0.5 * 1.2) << d.first << "-" << d.second;
  }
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
