// What Reconstruct does with degenerate input: it names the degeneracy in a
// warning and still returns a finite result that fits the pixels (or, for input
// too small to reconstruct, fails with a message), never NaN cameras.
#include "psfm/core/validation.h"
#include "psfm/pipeline/reconstruct.h"
#include "support/degenerate_scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using testing::DegenerateKind;
using testing::MakeDegenerateScene;

bool HasWarning(const ReconstructionSummary& s, const std::string& code) {
  for (const Warning& w : s.warnings) {
    if (w.code == code) return true;
  }
  return false;
}

void ExpectFiniteFit(const ReconstructionSummary& s, const Reconstruction& r) {
  ASSERT_TRUE(s.success) << s.message;
  for (const Mat34& P : r.cameras) EXPECT_TRUE(P.allFinite());
  EXPECT_TRUE(r.points.allFinite());
  EXPECT_LT(s.final_stats.mean_px, 1.0);  // 0.5 px of noise
}

TEST(DegenerateInput, EachDegeneracyIsNamedAndTheResultStaysFinite) {
  const std::pair<DegenerateKind, const char*> cases[] = {
      {DegenerateKind::kPlanar, "planar_scene"},
      {DegenerateKind::kPureRotation, "pure_rotation"},
      {DegenerateKind::kForwardMotion, "forward_motion"},
      {DegenerateKind::kRepeatedFirst, "zero_baseline"},
  };
  for (const auto& [kind, code] : cases) {
    SCOPED_TRACE(code);
    for (const char* method : {"auto", "ba"}) {
      ReconstructionOptions options;
      options.method = method;
      Reconstruction result;
      const ReconstructionSummary s = Reconstruct(options, MakeDegenerateScene(kind, 1).tracks, &result);
      ExpectFiniteFit(s, result);
      EXPECT_TRUE(HasWarning(s, code));
    }
  }
  Reconstruction result;
  const ReconstructionSummary s =
      Reconstruct(ReconstructionOptions(), MakeDegenerateScene(DegenerateKind::kGeneral, 1).tracks, &result);
  ExpectFiniteFit(s, result);
  // Centres on an arc about the cube with one camera are a circular motion,
  // which the pipeline points out (the turntable model fits it); nothing else.
  for (const Warning& w : s.warnings) {
    EXPECT_EQ(w.code, "circular_motion") << w.message;
  }
}

// A frame that sees almost nothing: validation with drop_weak_frames (what
// psfm reconstruct uses) takes it out, names it, and the rest is reconstructed;
// Reconstruct given the frame leaves it out itself.
TEST(DegenerateInput, AFrameThatSeesAlmostNothingIsDroppedAndTheRestReconstructed) {
  const Tracks full = MakeDegenerateScene(DegenerateKind::kGeneral, 2).tracks;
  RawTracks raw;
  raw.source = "weak.txt";
  raw.frames.resize(8);
  for (int f = 0; f < 8; ++f) raw.frames[f].label = f;
  for (const Observation& o : full.observations()) {
    if (o.frame == 5 && o.track >= 4) continue;  // frame 5 sees 4 tracks
    raw.observations.push_back({o.x, o.y, o.track, o.frame, 0});
  }
  ValidationOptions v;
  v.drop_weak_frames = true;
  ValidationSummary vs;
  const Result<Tracks> tracks = ValidateTracks(raw, v, &vs);
  ASSERT_TRUE(tracks.ok()) << tracks.status().ToString();
  EXPECT_EQ(vs.dropped_frame_labels, (std::vector<std::int64_t>{5}));
  EXPECT_EQ(tracks->num_frames(), 7);
  Reconstruction result;
  const ReconstructionSummary s = Reconstruct(ReconstructionOptions(), *tracks, &result);
  ExpectFiniteFit(s, result);
  // Given to Reconstruct as it is, the frame gets a NaN camera, the others the
  // same result as without it, and a warning names it.
  ValidationSummary kept;
  const Result<Tracks> all = ValidateTracks(raw, ValidationOptions(), &kept);
  ASSERT_TRUE(all.ok());
  Reconstruction with_weak;
  const ReconstructionSummary s2 = Reconstruct(ReconstructionOptions(), *all, &with_weak);
  ASSERT_TRUE(s2.success) << s2.message;
  ASSERT_EQ(with_weak.cameras.size(), 8u);
  EXPECT_FALSE(with_weak.cameras[5].allFinite());
  for (int f = 0; f < 8; ++f) {
    if (f == 5) continue;
    EXPECT_TRUE((with_weak.cameras[f].array() == result.cameras[f < 5 ? f : f - 1].array()).all())
        << "frame " << f;
  }
  EXPECT_TRUE((with_weak.points.array() == result.points.array()).all());
  ASSERT_FALSE(s2.warnings.empty());
  EXPECT_EQ(s2.warnings[0].code, "frames_without_camera");
  EXPECT_THAT(s2.warnings[0].message, ::testing::HasSubstr("frame(s) 5 (4 observations)"));
}

TEST(DegenerateInput, TooFewFramesOrPointsFailWithAMessage) {
  const Tracks full = MakeDegenerateScene(DegenerateKind::kGeneral, 3).tracks;
  std::vector<Observation> one_frame, five_points;
  for (const Observation& o : full.observations()) {
    if (o.frame == 0) one_frame.push_back(o);
    if (o.track < 5) five_points.push_back(o);
  }
  Reconstruction result;
  ReconstructionSummary s = Reconstruct(ReconstructionOptions(), Tracks(1, 60, one_frame), &result);
  EXPECT_FALSE(s.success);
  EXPECT_THAT(s.message, ::testing::HasSubstr("at least 2 frames"));
  s = Reconstruct(ReconstructionOptions(), Tracks(8, 5, five_points), &result);
  EXPECT_FALSE(s.success);
  EXPECT_THAT(s.message, ::testing::HasSubstr("6 tracks"));
}

}  // namespace
}  // namespace psfm
