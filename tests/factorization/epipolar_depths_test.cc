#include "psfm/factorization/epipolar_depths.h"

#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/linalg/svd.h"
#include "psfm/synthetic/scenes.h"
#include "support/test_support.h"

namespace psfm {
namespace {

TEST(EpipolarDepths, NoiseFreeDepthsAreTheTrueOnesUpToRowAndColumnScales) {
  MahamudSceneOptions options;
  options.noise_px = 0;
  const SyntheticScene scene = MakeMahamudScene(options, 9);
  Result<MatX> z = EpipolarDepths(scene.tracks);
  ASSERT_TRUE(z.ok()) << z.status().ToString();
  const int m = scene.tracks.num_frames(), n = scene.tracks.num_tracks();
  // z_ij / true_ij = a_i b_j: the ratio matrix has rank one.
  MatX ratio(m, n);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      ratio(i, j) = (*z)(i, j) / ProjectiveDepth(scene.cameras[i], Homogeneous(Vec3(scene.points.col(j))));
    }
  }
  const VecX s = ComputeSvd(ratio).singular_values;
  EXPECT_LT(s(1), 1e-8 * s(0));
}

TEST(EpipolarDepths, FailsWhenAPairDoesNotDetermineF) {
  std::vector<Observation> obs;
  for (int f = 0; f < 3; ++f)
    for (int j = 0; j < 7; ++j) obs.push_back({1.0 * j + f, 2.0 * j * j, f, j});
  EXPECT_FALSE(EpipolarDepths(Tracks(3, 7, obs)).ok());
}

}  // namespace
}  // namespace psfm
