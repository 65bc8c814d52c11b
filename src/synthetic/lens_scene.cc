#include <cmath>
#include <string>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/synthetic/scenes.h"
#include "scene_random.h"

namespace psfm {

using synthetic_internal::SceneRandom;
using synthetic_internal::Stream;

RadialDistortion ImageLens(int width, int height, double k1, double k2) {
  RadialDistortion lens;
  lens.centre = Vec2(0.5 * (width - 1), 0.5 * (height - 1));
  lens.unit = 0.5 * std::hypot(width, height);
  lens.k1 = k1;
  lens.k2 = k2;
  return lens;
}

SyntheticScene WithLenses(SyntheticScene scene, const std::vector<RadialDistortion>& lenses,
                          std::uint64_t seed) {
  const Tracks& tracks = scene.tracks;
  PSFM_CHECK_MSG(static_cast<int>(lenses.size()) == tracks.num_frames(),
                 lenses.size() << " lenses for " << tracks.num_frames() << " frames");
  PSFM_CHECK_MSG(scene.outliers.empty(), "WithLenses: the scene has outliers");
  SceneRandom noise(seed, Stream::kNoise);
  std::vector<Observation> observations(tracks.observations().begin(), tracks.observations().end());
  for (Observation& o : observations) {
    const Vec2 x = Distort(lenses[o.frame], Project(scene.cameras[o.frame],
                                                    Vec3(scene.points.col(o.track))));
    o.x = x.x() + scene.noise_px * noise.Gaussian();
    o.y = x.y() + scene.noise_px * noise.Gaussian();
  }
  std::vector<FrameInfo> infos = tracks.frame_infos();
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) infos[f].lens = lenses[f];
  Tracks seen(tracks.num_frames(), tracks.num_tracks(), std::move(observations));
  seen.set_frame_infos(std::move(infos));
  seen.set_track_labels(tracks.track_labels());
  scene.tracks = std::move(seen);
  return scene;
}

}  // namespace psfm
